# Unit tests: one doctest binary over tests/<folder>/*_test.cpp, the folders mirroring the source
# folders (plus contract/: what every registered component must satisfy). ctest runs it once per
# folder (doctest's --source-file filter) under a label of that folder's name, so `ctest -L
# federation` runs the tests that guard federation/. End-to-end tests drive the fedrl binary
# through the scripts in tests/e2e/ (label e2e). Their inputs are in tests/data/.
file(GLOB_RECURSE FEDRL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cpp)
# cli/command_line.cpp too: the command line's own tests (tests/cli/).
add_executable(fedrl_tests main.cpp ${FEDRL_TEST_SOURCES} ${FEDRL_OBJECTS}
               ${CMAKE_SOURCE_DIR}/cli/command_line.cpp)
target_include_directories(fedrl_tests PRIVATE ${DOCTEST_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}
                           ${FEDRL_INCLUDE_ROOT}/cli)
target_link_libraries(fedrl_tests PRIVATE fedrl_experiments Boost::program_options)
# The SimGrid tests load the simgrid module as fedrl does (dlopen, named by FEDRL_SIMGRID_MODULE).
set_target_properties(fedrl_tests PROPERTIES ENABLE_EXPORTS ON)
add_dependencies(fedrl_tests fedrl_simgrid)
target_compile_definitions(fedrl_tests PRIVATE
  FEDRL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  FEDRL_SIMGRID_MODULE_PATH="$<TARGET_FILE:fedrl_simgrid>")

set(FEDRL_TEST_FOLDERS engine network envs agents federation analysis scenarios experiments cli
    contract)
foreach(folder ${FEDRL_TEST_FOLDERS})
  add_test(NAME unit-${folder} COMMAND fedrl_tests --source-file=*tests/${folder}/*)
  set_tests_properties(unit-${folder} PROPERTIES LABELS "unit;${folder}")
endforeach()

set(E2E ${CMAKE_CURRENT_SOURCE_DIR}/e2e)
function(fedrl_e2e name script)
  add_test(NAME ${name} COMMAND bash ${E2E}/${script} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS e2e)
endfunction()
fedrl_e2e(e2e e2e.sh $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
# The corpus of bad inputs (tests/data/bad/): each exits 2 with its message and writes nothing.
fedrl_e2e(bad-inputs bad_inputs.sh $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
# tools/convert_fedscale_traces.py on pickles with FedScale's structure, and a run on its output.
fedrl_e2e(convert-traces convert_traces_test.sh $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
# The report (analysis/report.py through fedrl report): needs matplotlib/numpy for /usr/bin/python3.
fedrl_e2e(report report_test.sh $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
# The simgrid model as a run-time module, its install, and what needs a process per SimGrid run.
fedrl_e2e(e2e-simgrid simgrid_e2e.sh $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
# One sweep spread over tasks under a real Slurm started on this machine, and under GNU parallel
# on localhost, against one machine's run (installs slurm-wlm, munge and parallel if missing). In
# the Release build only: the sanitizer build runs the same shard and merge code in e2e.
if(NOT FEDRL_SANITIZE)
  fedrl_e2e(e2e-slurm cluster_e2e.sh slurm $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
  fedrl_e2e(e2e-parallel cluster_e2e.sh parallel $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
  set_tests_properties(e2e-slurm e2e-parallel PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
endif()

# The Python module (python/): tests/python/ under pytest, and every script of examples/python/,
# with Debian's python3 (label python).
if(FEDRL_PYTHON)
  set(FEDRL_PY_ENV PYTHONPATH=${CMAKE_BINARY_DIR}/python PYTHONDONTWRITEBYTECODE=1
      FEDRL_SOURCE_DIR=${CMAKE_SOURCE_DIR} FEDRL_PROGRAM=$<TARGET_FILE:fedrl>)
  add_test(NAME python COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
           ${CMAKE_CURRENT_SOURCE_DIR}/python)
  fedrl_e2e(python-examples python_examples.sh ${Python_EXECUTABLE} ${CMAKE_SOURCE_DIR})
  set_tests_properties(python python-examples PROPERTIES LABELS python
                       ENVIRONMENT "${FEDRL_PY_ENV}")
endif()

# No two modules include each other (the layers themselves are enforced by the build).
add_test(NAME includes COMMAND python3 ${CMAKE_SOURCE_DIR}/tools/check_includes.py ${CMAKE_SOURCE_DIR})
set_tests_properties(includes PROPERTIES LABELS contract)
