# The DEM engine, one folder per library; the arrows are the only dependencies allowed (checked
# by tests/layering/check_layers.sh):
#   core        the DEM core: particles, contact laws, the frame's geometry and contact, the
#               neighbour list, the integrator, checkpoints. Eigen only: no JSON, no CGAL.
#   io          -> core             scenes (JSON), the scene runner, VTK output, the strict JSON reader
#   stats       -> core             the clog statistics
#   frame       -> core             building a Voronoi frame (CGAL), its mesh and volume
#   bench       -> core, frame      the benchmark fixtures
#   experiment  -> core, io, stats, frame   the paper's experiment for one job
# Nothing in engine/ depends on orchestrator/ (the engine must stay usable alone).
add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(stats)
add_subdirectory(frame)
add_subdirectory(bench)
add_subdirectory(experiment)
