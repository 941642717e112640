# Runs the CLI in a scratch folder of its own and checks what it did to the files there: that an
# input it was asked to overwrite is unchanged, that a failed command left no output behind, no
# temporary file either.
#   cmake -DWORK=dir -DCOMMAND="exe@@arg@@..." -DEXPECT_EXIT=N
#         [-DCOPY="src>name@@..."]        files copied into WORK before the run (fresh each time;
#                                          name may be in a folder of WORK, made as needed)
#         [-DENV="VAR=value@@..."]         the environment of the command (@WORK@ allowed)
#         [-DLINK="target>name@@..."]     symbolic links made in WORK
#         [-DPREPARE="exe@@arg@@..."]     a command run in WORK first (it must succeed)
#         [-DSTDOUT_FILE=/dev/full]       standard output to this file
#         [-DEXPECT_STDOUT=regex] [-DEXPECT_STDERR=regex]
#         [-DUNCHANGED="name@@..."]       files of WORK that must still equal what was copied
#         [-DABSENT="name@@..."]          files of WORK that must not exist afterwards
#         [-DPRESENT="name@@..."]         files of WORK that must exist afterwards
#         -P run_outputs.cmake
# Arguments of COMMAND may name files of WORK as @WORK@/name.
cmake_minimum_required(VERSION 3.20)  # policies: "@WORK@" is text, not a variable reference
foreach(v COMMAND PREPARE COPY LINK UNCHANGED ABSENT PRESENT ENV)
  string(REPLACE "@@" ";" ${v} "${${v}}")
endforeach()
string(REPLACE "@WORK@" "${WORK}" ENV "${ENV}")
if(ENV)
  set(COMMAND ${CMAKE_COMMAND} -E env ${ENV} ${COMMAND})
endif()
string(REPLACE "@WORK@" "${WORK}" COMMAND "${COMMAND}")
string(REPLACE "@WORK@" "${WORK}" PREPARE "${PREPARE}")
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
foreach(pair IN LISTS COPY)
  string(REPLACE ">" ";" pair "${pair}")
  list(GET pair 0 src)
  list(GET pair 1 name)
  get_filename_component(folder "${name}" DIRECTORY)
  file(MAKE_DIRECTORY "${WORK}/${folder}" "${WORK}/.originals/${folder}")
  file(COPY_FILE "${src}" "${WORK}/${name}")
  file(COPY_FILE "${src}" "${WORK}/.originals/${name}")
endforeach()
foreach(pair IN LISTS LINK)
  string(REPLACE ">" ";" pair "${pair}")
  list(GET pair 0 target)
  list(GET pair 1 name)
  file(CREATE_LINK "${target}" "${WORK}/${name}" SYMBOLIC)
endforeach()
if(PREPARE)
  execute_process(COMMAND ${PREPARE} WORKING_DIRECTORY "${WORK}" RESULT_VARIABLE prepared OUTPUT_VARIABLE out
    ERROR_VARIABLE err)
  if(NOT prepared EQUAL 0)
    message(FATAL_ERROR "preparing failed (${prepared}): ${PREPARE}\n${out}${err}")
  endif()
endif()
if(DEFINED STDOUT_FILE)
  execute_process(COMMAND ${COMMAND} WORKING_DIRECTORY "${WORK}" RESULT_VARIABLE rc OUTPUT_FILE "${STDOUT_FILE}"
    ERROR_VARIABLE err)
  set(out "")
else()
  execute_process(COMMAND ${COMMAND} WORKING_DIRECTORY "${WORK}" RESULT_VARIABLE rc OUTPUT_VARIABLE out
    ERROR_VARIABLE err)
endif()
if(NOT rc EQUAL EXPECT_EXIT)
  message(FATAL_ERROR "exit status ${rc}, expected ${EXPECT_EXIT}\nstdout:\n${out}\nstderr:\n${err}")
endif()
if(DEFINED EXPECT_STDOUT AND NOT out MATCHES "${EXPECT_STDOUT}")
  message(FATAL_ERROR "stdout does not match '${EXPECT_STDOUT}':\n${out}")
endif()
if(DEFINED EXPECT_STDERR AND NOT err MATCHES "${EXPECT_STDERR}")
  message(FATAL_ERROR "stderr does not match '${EXPECT_STDERR}':\n${err}")
endif()
foreach(name IN LISTS UNCHANGED)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${WORK}/${name}" "${WORK}/.originals/${name}"
    RESULT_VARIABLE same)
  if(NOT same EQUAL 0)
    message(FATAL_ERROR "${name} was changed")
  endif()
endforeach()
foreach(name IN LISTS ABSENT)
  if(EXISTS "${WORK}/${name}")
    message(FATAL_ERROR "${name} exists: a failed command must leave no output behind")
  endif()
endforeach()
foreach(name IN LISTS PRESENT)
  if(NOT EXISTS "${WORK}/${name}")
    message(FATAL_ERROR "${name} was not written")
  endif()
endforeach()
# No temporary file (".NAME.XXXXXX") is left, whatever happened, in WORK or a folder of it.
file(GLOB_RECURSE hidden RELATIVE "${WORK}" "${WORK}/.*" "${WORK}/*/.*")
set(leftovers "")
foreach(name IN LISTS hidden)
  get_filename_component(base "${name}" NAME)
  if(base MATCHES "^\\..+\\.[A-Za-z0-9][A-Za-z0-9][A-Za-z0-9][A-Za-z0-9][A-Za-z0-9][A-Za-z0-9]$")
    list(APPEND leftovers "${name}")
  endif()
endforeach()
if(leftovers)
  message(FATAL_ERROR "temporary files left behind: ${leftovers}")
endif()
