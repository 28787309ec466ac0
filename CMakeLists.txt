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
# FEDRL_LIBCXX: build against libc++ (clang++ only) the library layers and fedrl-fingerprints
# alone, for the comparison of tools/compilers.sh: the SimGrid module, the command line (Boost's
# compiled program_options), the allocator build and the tests need libraries built for
# libstdc++; fmt and toml++ are used header-only.
option(FEDRL_LIBCXX "Build the layers and fedrl-fingerprints against libc++ (clang++)" OFF)
if(FEDRL_LIBCXX)
  add_compile_options(-stdlib=libc++)
  add_link_options(-stdlib=libc++)
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
if(FEDRL_LIBCXX)
  find_package(Boost 1.74 REQUIRED)
  add_library(fedrl_toml INTERFACE)
  target_include_directories(fedrl_toml INTERFACE ${TOMLPP_INCLUDE_DIRS})
  target_compile_definitions(fedrl_toml INTERFACE TOML_HEADER_ONLY=1)
  set(FEDRL_TOML fedrl_toml)
  set(FEDRL_FMT fmt::fmt-header-only)
else()
  pkg_check_modules(SIMGRID REQUIRED IMPORTED_TARGET simgrid)
  find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
  set(FEDRL_TOML PkgConfig::TOMLPP)
  set(FEDRL_FMT fmt::fmt)
endif()
find_package(Threads REQUIRED)
# The sanitizer and libc++ builds build the layers and their tests only (no module, no allocator
# build): what they link needs libraries built for them.
if(FEDRL_SANITIZE OR FEDRL_LIBCXX)
  set(FEDRL_EXTRAS_DEFAULT OFF)
else()
  set(FEDRL_EXTRAS_DEFAULT ON)
endif()
# FEDRL_PYTHON: the Python module (python/), built against Debian's python3 by default
# (-DPython_EXECUTABLE=... for another interpreter of the same kind). The layers are then compiled
# position-independent, as a shared module needs; without semantic interposition, so that calls
# within the library are inlined as in an executable.
option(FEDRL_PYTHON "Build the fedrl Python module" ${FEDRL_EXTRAS_DEFAULT})
if(FEDRL_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()
find_path(DOCTEST_INCLUDE_DIR doctest/doctest.h REQUIRED)
# fedrl-mimalloc: the fedrl program linked with mimalloc, on 2 MiB pages where the kernel grants
# them (scenarios/fedrl_main.cpp). `fedrl run` hands it runs of 10,000 agents or more (not
# simgrid ones): a federation of 100,000 agents holds about 1.4 GB of parameters and messages in
# blocks of a few kB, and under glibc's malloc on 4 kB pages most of a round went to malloc's bins,
# page faults and TLB misses. Not with the sanitizers, which bring their own allocator.
option(FEDRL_MIMALLOC "Build fedrl-mimalloc for large runs" ${FEDRL_EXTRAS_DEFAULT})
if(FEDRL_MIMALLOC)
  find_package(mimalloc 2.0 REQUIRED)
endif()

# One library per folder, linked in the layer order below. Each library's headers are visible
# only to the libraries that link it: its include root (build/include/<folder>/) holds a link to
# its folder alone, so an include that runs back up a layer fails to compile. Layers, from the
# ground up (each may use only those before it):
#   engine; network (engine); envs (engine); agents (envs); federation (agents, network);
#   analysis (engine); scenarios (federation, analysis); experiments (scenarios); cli (all).
set(FEDRL_INCLUDE_ROOT ${CMAKE_BINARY_DIR}/include)
function(fedrl_layer folder)
  cmake_parse_arguments(L "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  list(FILTER sources EXCLUDE REGEX "/network/simgrid_(network|platform)\\.cpp$")
  set(root ${FEDRL_INCLUDE_ROOT}/${folder})
  file(MAKE_DIRECTORY ${root})
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${folder} ${root}/${folder} SYMBOLIC)
  add_library(fedrl_${folder} STATIC ${sources})
  target_include_directories(fedrl_${folder} PUBLIC ${root})
  target_link_libraries(fedrl_${folder} PUBLIC ${L_DEPS} PRIVATE ${L_PRIVATE_DEPS})
endfunction()

fedrl_layer(engine DEPS ${FEDRL_FMT} ${FEDRL_TOML} Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(fedrl_engine PUBLIC
  FEDRL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}" FEDRL_VERSION="${PROJECT_VERSION}"
  PRIVATE FEDRL_HELPER_INSTALL_DIR="${CMAKE_INSTALL_FULL_LIBDIR}/fedrl")
fedrl_layer(network DEPS fedrl_engine)
fedrl_layer(envs DEPS fedrl_engine)
fedrl_layer(agents DEPS fedrl_envs Eigen3::Eigen)
fedrl_layer(federation DEPS fedrl_agents fedrl_network PRIVATE_DEPS Boost::headers)
fedrl_layer(analysis DEPS fedrl_engine Eigen3::Eigen nlohmann_json::nlohmann_json
            PRIVATE_DEPS Boost::headers)
fedrl_layer(scenarios DEPS fedrl_federation fedrl_analysis)
fedrl_layer(experiments DEPS fedrl_scenarios)
set(FEDRL_LAYERS fedrl_engine fedrl_network fedrl_envs fedrl_agents fedrl_federation
    fedrl_analysis fedrl_scenarios fedrl_experiments)

# The simgrid network model is a module loaded at run time (network/simgrid_module.cpp) only when
# a scenario asks for network.model = "simgrid": linking SimGrid (and through it ns-3) into every
# process would cost each start-up tens of milliseconds of static initialisers. Only the module
# links SimGrid; it resolves fedrl's own symbols against the executable that loads it (hence
# ENABLE_EXPORTS on the executables). Built next to the fedrl binary, where the loader looks first.
if(NOT FEDRL_LIBCXX)
add_library(fedrl_simgrid MODULE network/simgrid_network.cpp network/simgrid_platform.cpp)
target_include_directories(fedrl_simgrid PRIVATE ${FEDRL_INCLUDE_ROOT}/engine
                           ${FEDRL_INCLUDE_ROOT}/network)
target_link_libraries(fedrl_simgrid PRIVATE PkgConfig::SIMGRID fmt::fmt)
set_target_properties(fedrl_simgrid PROPERTIES PREFIX "lib" OUTPUT_NAME fedrl_simgrid
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Every object of every layer goes into the executables (not only those an archive would give
# them), so that every symbol the module needs is there; linking the top layer brings the usage
# requirements (include roots, external libraries).
endif()
set(FEDRL_OBJECTS "")
foreach(layer ${FEDRL_LAYERS})
  list(APPEND FEDRL_OBJECTS $<TARGET_OBJECTS:${layer}>)
endforeach()
file(GLOB FEDRL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
file(MAKE_DIRECTORY ${FEDRL_INCLUDE_ROOT}/cli)
file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/cli ${FEDRL_INCLUDE_ROOT}/cli/cli SYMBOLIC)
function(fedrl_program name)
  add_executable(${name} ${FEDRL_CLI_SOURCES} ${FEDRL_OBJECTS})
  target_include_directories(${name} PRIVATE ${FEDRL_INCLUDE_ROOT}/cli)
  target_link_libraries(${name} PRIVATE ${ARGN} fedrl_experiments Boost::program_options)
  set_target_properties(${name} PROPERTIES ENABLE_EXPORTS ON)
endfunction()
# fedrl-fingerprints (cli/fingerprints/): one run's fingerprints, from the layers alone.
add_executable(fedrl-fingerprints cli/fingerprints/main.cpp ${FEDRL_OBJECTS})
target_link_libraries(fedrl-fingerprints PRIVATE fedrl_experiments)
if(FEDRL_LIBCXX)
  return()
endif()
fedrl_program(fedrl)
add_dependencies(fedrl fedrl_simgrid fedrl-fingerprints)
if(FEDRL_MIMALLOC)
  # mimalloc first among the libraries, so that its malloc and free serve the whole process.
  fedrl_program(fedrl-mimalloc mimalloc)
  target_compile_definitions(fedrl-mimalloc PRIVATE FEDRL_MIMALLOC=1)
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
install(DIRECTORY envs/gridworld/mazes DESTINATION ${CMAKE_INSTALL_DATADIR}/fedrl/envs/gridworld)
install(DIRECTORY envs/autonav/floorplans DESTINATION ${CMAKE_INSTALL_DATADIR}/fedrl/envs/autonav)
# Every folder of shipped scenarios (the TOML data beside the scenario code).
file(GLOB FEDRL_SCENARIO_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/*)
list(FILTER FEDRL_SCENARIO_DIRS EXCLUDE REGEX "\\.(cpp|hpp|md)$")
install(DIRECTORY ${FEDRL_SCENARIO_DIRS} DESTINATION ${CMAKE_INSTALL_DATADIR}/fedrl/scenarios)
install(FILES analysis/report.py analysis/gfunc.py DESTINATION ${CMAKE_INSTALL_DATADIR}/fedrl/analysis)
install(DIRECTORY analysis/fedrl_report DESTINATION ${CMAKE_INSTALL_DATADIR}/fedrl/analysis
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)

# The Python package: build/python/fedrl/ (python/fedrl/*.py and the _fedrl module), importable
# with PYTHONPATH=build/python (tools/build.sh adds it to Debian's python3); `cmake --install`
# puts it in PREFIX/lib/pythonX.Y/dist-packages.
if(FEDRL_PYTHON)
  pybind11_add_module(_fedrl NO_EXTRAS python/module.cpp python/components.cpp ${FEDRL_OBJECTS})
  file(MAKE_DIRECTORY ${FEDRL_INCLUDE_ROOT}/python)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/python ${FEDRL_INCLUDE_ROOT}/python/python SYMBOLIC)
  target_include_directories(_fedrl PRIVATE ${FEDRL_INCLUDE_ROOT}/python)
  target_link_libraries(_fedrl PRIVATE fedrl_experiments)
  set_target_properties(_fedrl PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/fedrl)
  file(GLOB FEDRL_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/fedrl/*.py)
  add_custom_target(fedrl_python ALL
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/python/fedrl
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${FEDRL_PY_SOURCES} ${CMAKE_BINARY_DIR}/python/fedrl/
    DEPENDS ${FEDRL_PY_SOURCES})
  add_dependencies(_fedrl fedrl_python)
  add_dependencies(fedrl _fedrl)
  set(FEDRL_PY_DEST ${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages/fedrl)
  install(TARGETS _fedrl LIBRARY DESTINATION ${FEDRL_PY_DEST})
  install(FILES ${FEDRL_PY_SOURCES} DESTINATION ${FEDRL_PY_DEST})
endif()

enable_testing()
add_subdirectory(tests)
