mantafsi_test(vortex_unit_tests
    SOURCES GaussianKernelTest.cpp ParticleSetTest.cpp FastSummationTest.cpp VortexSolverTest.cpp
            RemeshTest.cpp
    LIBS mantafsi_vortex
    LABELS unit
    TIMEOUT 90)
