mantafsi_test(vortex_unit_tests
    SOURCES GaussianKernelTest.cpp ParticleSetTest.cpp FastSummationTest.cpp VortexSolverTest.cpp
    LIBS mantafsi_vortex
    LABELS unit
    TIMEOUT 90)
