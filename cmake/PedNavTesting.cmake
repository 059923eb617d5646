# One helper registers every QTest executable with ctest.
#   pednav_add_test(NAME SOURCES a.cpp b.cpp LIBS x y LABELS unit|data|gui|bench [TIMEOUT s])
# Tests run with QT_QPA_PLATFORM=offscreen and know where ../shared/data is
# (PEDNAV_SHARED_DATA) and where the sources are (PEDNAV_SOURCE_DIR).
# Tests labelled 'bench' are built but excluded from the default run
# (ctest -LE bench); run them with `ctest -L bench`.
function(pednav_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} Qt5::Test pednav_test_support)
  pednav_warnings(${name})
  set_target_properties(${name} PROPERTIES AUTOMOC ON)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES
    LABELS "${T_LABELS}"
    TIMEOUT ${T_TIMEOUT}
    ENVIRONMENT "QT_QPA_PLATFORM=offscreen;PEDNAV_SHARED_DATA=${PEDNAV_SHARED_DATA};PEDNAV_SOURCE_DIR=${CMAKE_SOURCE_DIR};PEDNAV_CLI=$<TARGET_FILE:pednav-cli>")
endfunction()
