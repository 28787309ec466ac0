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

find_package(PkgConfig REQUIRED)
pkg_check_modules(SIMGRID REQUIRED IMPORTED_TARGET simgrid)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(Threads REQUIRED)
find_path(DOCTEST_INCLUDE_DIR doctest/doctest.h REQUIRED)

add_library(fedrl_core STATIC
  engine/simulation.cpp engine/rng.cpp engine/trace.cpp
  network/network_model.cpp network/factory.cpp network/link_params.cpp
  network/analytic_network.cpp network/simgrid_network.cpp
  agents/policy.cpp agents/learner.cpp agents/aggregation.cpp agents/episode.cpp
  agents/federation.cpp agents/coma.cpp agents/attack.cpp agents/attack_random.cpp
  agents/attack_opposite_goal.cpp agents/attack_adaming.cpp
  scenarios/params.cpp scenarios/params_network.cpp scenarios/scenario.cpp scenarios/environments.cpp
  scenarios/files.cpp scenarios/runner.cpp scenarios/sweep.cpp scenarios/bench.cpp scenarios/gridworld/gridworld.cpp
  agents/cnn_policy.cpp scenarios/params_autonav.cpp scenarios/autonav/autonav.cpp
  scenarios/autonav/trajectory_svg.cpp
  analysis/metrics.cpp analysis/json.cpp analysis/summary.cpp)
target_include_directories(fedrl_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(fedrl_core PUBLIC FEDRL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                           FEDRL_VERSION="${PROJECT_VERSION}")
target_link_libraries(fedrl_core PUBLIC Eigen3::Eigen PkgConfig::TOMLPP fmt::fmt
                      nlohmann_json::nlohmann_json Threads::Threads)
# SimGrid is linked privately: only network/simgrid*.cpp include its headers.
target_link_libraries(fedrl_core PRIVATE PkgConfig::SIMGRID Boost::headers)

add_executable(fedrl scenarios/fedrl_main.cpp scenarios/command_line.cpp)
target_link_libraries(fedrl PRIVATE fedrl_core Boost::program_options)

enable_testing()
add_subdirectory(tests)
