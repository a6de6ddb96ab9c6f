mantafsi_test(interface_verification_tests
    SOURCES RbfMappingConvergenceTest.cpp AddedMassModelProblemTest.cpp BeamPointsConvergenceTest.cpp
    LIBS mantafsi_interface
    LABELS verification
    TIMEOUT 60)
