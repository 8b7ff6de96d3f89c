# CHDQN_GIT_COMMIT: the commit the binary was built from (written into every summary.json).
# Re-evaluated at build time so a rebuild after a commit records the new commit.
set(CHDQN_VERSION_FILE "${CMAKE_BINARY_DIR}/generated/chdqn/version.cpp")
add_custom_target(chdqn_version_file
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CHDQN_VERSION_FILE}
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/WriteVersion.cmake
  BYPRODUCTS ${CHDQN_VERSION_FILE}
  COMMENT "Recording the git commit")
