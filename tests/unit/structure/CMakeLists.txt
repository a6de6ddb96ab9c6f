mantafsi_test(structure_unit_tests SOURCES KernelTangentTest.cpp StructuralSystemTest.cpp
              LIBS mantafsi_structure LABELS unit TIMEOUT 90)
# The kernel test checks private AD kernels against finite differences.
target_include_directories(structure_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../../engine/src/structure)
