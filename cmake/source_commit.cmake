# Run at every build (cmake/library.cmake): writes OUT, a C++ file defining
# sensorcl::source_commit() as the git commit of SRC ("-dirty" when tracked
# files differ from it; "unknown" outside a git checkout or without git).
# The file is rewritten only when the text changes, so an unchanged commit
# rebuilds nothing.
set(commit "unknown")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${SRC}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SRC}" rev-parse HEAD
                  OUTPUT_VARIABLE head RESULT_VARIABLE head_status OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(head_status EQUAL 0 AND head MATCHES "^[0-9a-f]+$")
    set(commit "${head}")
    execute_process(COMMAND "${GIT_EXECUTABLE}" --no-optional-locks -C "${SRC}" status --porcelain --untracked-files=no
                    OUTPUT_VARIABLE changes RESULT_VARIABLE status_status ERROR_QUIET)
    if(NOT status_status EQUAL 0 OR NOT changes STREQUAL "")
      set(commit "${commit}-dirty")
    endif()
  endif()
endif()
set(text "// Generated at build time by cmake/source_commit.cmake.\n#include \"sensorcl/version.hpp\"\n\nnamespace sensorcl {\n\nconst char* source_commit() { return \"${commit}\"; }\n\n}  // namespace sensorcl\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
