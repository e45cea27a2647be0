# The SQLite store: the connection wrapper and the migrations of schema/migrations/, listed here
# in order (each file's number is its version).
set(POREFLOW_MIGRATIONS 0001_initial.sql 0002_axis_indexes.sql 0003_checkpoint_hash.sql
    0004_attempt_owns_job.sql 0005_study_setups.sql 0006_daemon_runs.sql 0007_explicit_fill.sql)
set(POREFLOW_MIGRATION_ENTRIES "")
foreach(file IN LISTS POREFLOW_MIGRATIONS)
  set(path ${PROJECT_SOURCE_DIR}/schema/migrations/${file})
  file(READ ${path} sql)
  string(REGEX MATCH "^[0-9]+" number ${file})
  math(EXPR version "${number}")
  string(APPEND POREFLOW_MIGRATION_ENTRIES
         "    {${version}, \"${file}\", R\"POREFLOW_SQL(${sql})POREFLOW_SQL\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${path})
endforeach()
configure_file(MigrationList.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/MigrationList.cpp @ONLY)
