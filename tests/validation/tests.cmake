# Physics validation tests. Each: poreflow_test(NAME validation|long validation/FILE.cpp)
include(${CMAKE_CURRENT_LIST_DIR}/impact.cmake OPTIONAL)
include(${CMAKE_CURRENT_LIST_DIR}/bulk.cmake OPTIONAL)

# The experiment end to end: a small real job, stopped and resumed (one of the slowest of the
# tier: docs/validation.md, "Tests").
poreflow_test(test_experiment validation validation/test_experiment.cpp)
target_link_libraries(test_experiment PRIVATE poreflow_experiment)
add_dependencies(test_experiment poreflow)

# Opt-in (ctest -L long): the experiment against Eq. 1, Beverloo and the phase diagram's ends.
poreflow_test(test_experiment_long long validation/test_experiment_long.cpp)
target_link_libraries(test_experiment_long PRIVATE poreflow_experiment)

# The arrest and target-clog endings, and the single orifice.
poreflow_test(test_experiment_endings validation validation/test_experiment_endings.cpp)
target_link_libraries(test_experiment_endings PRIVATE poreflow_experiment)

# VTK snapshots of a job across a resume (a few seconds).
poreflow_test(test_experiment_vtk validation validation/test_experiment_vtk.cpp)
target_link_libraries(test_experiment_vtk PRIVATE poreflow_experiment)
