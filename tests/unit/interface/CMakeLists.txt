mantafsi_test(interface_unit_tests
    SOURCES RbfMappingTest.cpp BeamInterfacePointsTest.cpp FixedPointCouplingTest.cpp SpreadPointsTest.cpp
    LIBS mantafsi_interface
    LABELS unit
    TIMEOUT 60)
