find_package(GTest REQUIRED)
include(GoogleTest)

# mantafsi_test(<name> SOURCES ... LIBS ... LABELS ... [TIMEOUT s])
# One GoogleTest executable; each TEST becomes a ctest test carrying the labels.
function(mantafsi_test name)
    cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
    if(NOT T_TIMEOUT)
        set(T_TIMEOUT 120)
    endif()
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_LIBS} mantafsi_options GTest::gtest_main)
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
        PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
endfunction()

# Every folder below unit/, verification/ and integration/ with a CMakeLists.txt is a suite.
foreach(kind unit verification integration)
    file(GLOB suites LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*)
    foreach(suite ${suites})
        if(EXISTS ${suite}/CMakeLists.txt)
            add_subdirectory(${suite})
        endif()
    endforeach()
endforeach()
