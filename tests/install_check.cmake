# ctest install.RunsFromAnotherDirectory: `cmake --install` into a fresh prefix, then the
# installed CLI, started from another directory with no OPH_ASSET_DIR, finds the installed
# scenes (validate prints the scene file it read) and runs the default scene.
# Arguments: -DBUILD=<build dir> -DPREFIX=<install prefix>
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${PREFIX} RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed: ${rc}")
endif()
foreach(f bin/op-haptics-cli bin/op-haptics share/op-haptics/assets/scenes/bunny.toml share/op-haptics/assets/spidar/X5.toml)
  if(NOT EXISTS ${PREFIX}/${f})
    message(FATAL_ERROR "not installed: ${PREFIX}/${f}")
  endif()
endforeach()
set(ENV{OPH_ASSET_DIR} "")
execute_process(COMMAND ${PREFIX}/bin/op-haptics-cli validate --scene bunny
  WORKING_DIRECTORY ${PREFIX}/share RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^${PREFIX}/share/op-haptics/assets/scenes/bunny.toml: valid scene")
  message(FATAL_ERROR "the installed CLI did not read the installed scene (rc ${rc}):\n${out}${err}")
endif()
execute_process(COMMAND ${PREFIX}/bin/op-haptics-cli simulate --scene bunny --steps 20
  WORKING_DIRECTORY ${PREFIX}/share RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "scene bunny")
  message(FATAL_ERROR "the installed simulate --scene bunny failed (rc ${rc}):\n${out}${err}")
endif()
file(REMOVE_RECURSE ${PREFIX})
