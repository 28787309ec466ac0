cmake_minimum_required(VERSION 3.25)
project(fedrl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(FEDRL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(FEDRL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
# Determinism: no -ffast-math, no -march=native; FP contraction off so results do not depend on
# whether the compiler fuses a multiply-add.
add_compile_options(-Wall -Wextra -ffp-contract=off)

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SIMGRID REQUIRED IMPORTED_TARGET simgrid)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(Threads REQUIRED)
find_path(DOCTEST_INCLUDE_DIR doctest/doctest.h REQUIRED)
# fedrl-mimalloc: the fedrl program linked with mimalloc, on 2 MiB pages where the kernel grants
# them (scenarios/fedrl_main.cpp). `fedrl run` hands it runs of 10,000 agents or more (not
# simgrid ones): a federation of 100,000 agents holds about 1.4 GB of parameters and messages in
# blocks of a few kB, and under glibc's malloc on 4 kB pages most of a round went to malloc's bins,
# page faults and TLB misses. Not with the sanitizers, which bring their own allocator.
if(FEDRL_SANITIZE)
  set(FEDRL_MIMALLOC_DEFAULT OFF)
else()
  set(FEDRL_MIMALLOC_DEFAULT ON)
endif()
option(FEDRL_MIMALLOC "Build fedrl-mimalloc for large runs" ${FEDRL_MIMALLOC_DEFAULT})
if(FEDRL_MIMALLOC)
  find_package(mimalloc 2.0 REQUIRED)
endif()

add_library(fedrl_core STATIC
  engine/simulation.cpp engine/workers.cpp engine/rng.cpp engine/trace.cpp engine/process.cpp
  network/network_model.cpp network/factory.cpp network/link_params.cpp network/availability.cpp
  network/analytic_network.cpp network/simgrid_module.cpp network/platform_scan.cpp
  agents/policy.cpp agents/learner.cpp agents/aggregation.cpp agents/episode.cpp
  agents/federation.cpp agents/coma.cpp agents/attack.cpp agents/attack_random.cpp
  agents/attack_opposite_goal.cpp agents/attack_adaming.cpp
  agents/attack_ipm.cpp agents/attack_alie.cpp agents/attack_min_max.cpp agents/attack_min_sum.cpp
  agents/attack_sign_flip.cpp agents/attack_noise.cpp agents/attack_random_action.cpp
  agents/attack_reward_flip.cpp
  agents/strategy.cpp agents/strategy_fedrl.cpp agents/strategy_coma.cpp
  agents/aggregator.cpp agents/aggregator_mean.cpp agents/aggregator_median.cpp
  agents/aggregator_trimmed_mean.cpp agents/aggregator_krum.cpp agents/aggregator_multi_krum.cpp
  agents/aggregator_geometric_median.cpp agents/aggregator_centered_clipping.cpp
  agents/aggregator_norm_clipping.cpp
  agents/detector.cpp agents/detector_cusum.cpp agents/detector_reward_cusum.cpp
  scenarios/params.cpp scenarios/params_network.cpp scenarios/traces.cpp scenarios/scenario.cpp
  scenarios/environments.cpp
  scenarios/files.cpp scenarios/runner.cpp scenarios/sweep.cpp scenarios/worker.cpp scenarios/bench.cpp
  scenarios/gridworld/gridworld.cpp
  agents/cnn_policy.cpp scenarios/params_autonav.cpp scenarios/autonav/autonav.cpp
  scenarios/autonav/trajectory_svg.cpp
  analysis/metrics.cpp analysis/json.cpp analysis/summary.cpp)
target_include_directories(fedrl_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(fedrl_core PUBLIC FEDRL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                           FEDRL_VERSION="${PROJECT_VERSION}")
target_link_libraries(fedrl_core PUBLIC Eigen3::Eigen PkgConfig::TOMLPP fmt::fmt
                      nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS})
target_link_libraries(fedrl_core PRIVATE Boost::headers)
target_compile_definitions(fedrl_core PRIVATE
  FEDRL_HELPER_INSTALL_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/fedrl")

# The simgrid network model is a module loaded at run time (network/simgrid_module.cpp) only when
# a scenario asks for network.model = "simgrid": linking SimGrid (and through it ns-3) into every
# process would cost each start-up tens of milliseconds of static initialisers. Only the module
# links SimGrid; it resolves fedrl's own symbols against the executable that loads it (hence
# ENABLE_EXPORTS on the executables). Built next to the fedrl binary, where the loader looks first.
add_library(fedrl_simgrid MODULE network/simgrid_network.cpp)
target_include_directories(fedrl_simgrid PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fedrl_simgrid PRIVATE PkgConfig::SIMGRID fmt::fmt)
set_target_properties(fedrl_simgrid PROPERTIES PREFIX "lib" OUTPUT_NAME fedrl_simgrid
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_executable(fedrl scenarios/fedrl_main.cpp scenarios/command_line.cpp)
# The whole core archive, so that every symbol the module needs is in the executable.
target_link_libraries(fedrl PRIVATE $<LINK_LIBRARY:WHOLE_ARCHIVE,fedrl_core> Boost::program_options)
set_target_properties(fedrl PROPERTIES ENABLE_EXPORTS ON)
add_dependencies(fedrl fedrl_simgrid)
if(FEDRL_MIMALLOC)
  add_executable(fedrl-mimalloc scenarios/fedrl_main.cpp scenarios/command_line.cpp)
  # mimalloc first among the libraries, so that its malloc and free serve the whole process.
  target_link_libraries(fedrl-mimalloc PRIVATE mimalloc $<LINK_LIBRARY:WHOLE_ARCHIVE,fedrl_core>
                        Boost::program_options)
  target_compile_definitions(fedrl-mimalloc PRIVATE FEDRL_MIMALLOC=1)
  set_target_properties(fedrl-mimalloc PROPERTIES ENABLE_EXPORTS ON)
  add_dependencies(fedrl fedrl-mimalloc)
endif()

# `cmake --install build --prefix P`: P/bin/fedrl, P/lib/fedrl/libfedrl_simgrid.so and the shipped
# data (mazes, floor plans, scenarios, the report script) under P/share/fedrl, where an installed
# fedrl finds them.
install(TARGETS fedrl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS fedrl_simgrid LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/fedrl)
if(FEDRL_MIMALLOC)
  install(TARGETS fedrl-mimalloc RUNTIME DESTINATION ${CMAKE_INSTALL_LIBDIR}/fedrl)
endif()
install(DIRECTORY scenarios/gridworld/mazes DESTINATION ${CMAKE_INSTALL_DATADIR}/fedrl/scenarios/gridworld)
install(DIRECTORY scenarios/autonav/floorplans DESTINATION ${CMAKE_INSTALL_DATADIR}/fedrl/scenarios/autonav)
install(DIRECTORY scenarios/paper scenarios/examples scenarios/defenses DESTINATION ${CMAKE_INSTALL_DATADIR}/fedrl/scenarios)
install(FILES analysis/report.py analysis/gfunc.py DESTINATION ${CMAKE_INSTALL_DATADIR}/fedrl/analysis)

enable_testing()
add_subdirectory(tests)
