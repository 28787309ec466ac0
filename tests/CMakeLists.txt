# Unit tests: one doctest binary, one source file per module. End-to-end tests drive the fedrl
# binary through tests/e2e.sh.
add_executable(fedrl_tests
  main.cpp engine_test.cpp gridworld_test.cpp learner_test.cpp aggregation_test.cpp
  scenario_test.cpp attack_test.cpp coma_test.cpp golden_test.cpp autonav_test.cpp
  cnn_policy_test.cpp network_test.cpp rounds_test.cpp analysis_test.cpp conformance_test.cpp
  aggregator_test.cpp detector_test.cpp input_test.cpp federation_test.cpp trace_test.cpp
  deferred_test.cpp)
target_include_directories(fedrl_tests PRIVATE ${DOCTEST_INCLUDE_DIR})
target_link_libraries(fedrl_tests PRIVATE $<LINK_LIBRARY:WHOLE_ARCHIVE,fedrl_core>)
# The SimGrid tests load the simgrid module as fedrl does (dlopen, named by FEDRL_SIMGRID_MODULE).
set_target_properties(fedrl_tests PROPERTIES ENABLE_EXPORTS ON)
add_dependencies(fedrl_tests fedrl_simgrid)
target_compile_definitions(fedrl_tests PRIVATE FEDRL_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                           FEDRL_SIMGRID_MODULE_PATH="$<TARGET_FILE:fedrl_simgrid>")
add_test(NAME unit COMMAND fedrl_tests)
add_test(NAME e2e COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e.sh $<TARGET_FILE:fedrl>
         ${CMAKE_SOURCE_DIR})
# The corpus of bad inputs (tests/bad/): each exits 2 with its message and writes nothing.
add_test(NAME bad-inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.sh $<TARGET_FILE:fedrl>
         ${CMAKE_SOURCE_DIR})
# tools/convert_fedscale_traces.py on pickles with FedScale's structure, and a run on its output.
add_test(NAME convert-traces COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/convert_traces_test.sh
         $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
# The report (analysis/report.py through fedrl report): needs matplotlib/numpy for /usr/bin/python3.
add_test(NAME report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_test.sh $<TARGET_FILE:fedrl>
         ${CMAKE_SOURCE_DIR})
# The simgrid model as a run-time module, its install, and what needs a process per SimGrid run.
add_test(NAME e2e-simgrid COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/simgrid_e2e.sh $<TARGET_FILE:fedrl>
         ${CMAKE_SOURCE_DIR})
# One sweep spread over tasks under a real Slurm started on this machine, and under GNU parallel
# on localhost, against one machine's run (installs slurm-wlm, munge and parallel if missing). In
# the Release build only: the sanitizer build runs the same shard and merge code in e2e.
if(NOT FEDRL_SANITIZE)
  add_test(NAME e2e-slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_e2e.sh slurm
           $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
  add_test(NAME e2e-parallel COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster_e2e.sh parallel
           $<TARGET_FILE:fedrl> ${CMAKE_SOURCE_DIR})
  set_tests_properties(e2e-slurm e2e-parallel PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
endif()
