file(READ ${PROJECT_SOURCE_DIR}/schema/job.schema.json POREFLOW_JOB_SCHEMA)
file(READ ${PROJECT_SOURCE_DIR}/schema/result.schema.json POREFLOW_RESULT_SCHEMA)
configure_file(Schemas.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/ExperimentSchemas.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/schema/job.schema.json
             ${PROJECT_SOURCE_DIR}/schema/result.schema.json)

# The paper's experiment for one job: builds the frame, fills and settles the bed, releases it,
# measures the flow and writes the result document.
add_library(poreflow_experiment STATIC
  Experiment.cpp
  JobRunner.cpp
  JobSetup.cpp
  JobSpec.cpp
  JobState.cpp
  JsonSchema.cpp
  Measurements.cpp
  OrificeProfile.cpp
  ResultDocument.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/ExperimentSchemas.cpp
)
target_link_libraries(poreflow_experiment PUBLIC poreflow_core poreflow_io poreflow_stats poreflow_frame)
# The version lives in one place, the top CMakeLists' project(VERSION).
target_compile_definitions(poreflow_experiment PRIVATE POREFLOW_VERSION="${PROJECT_VERSION}")
target_compile_options(poreflow_experiment PRIVATE -fno-math-errno)
