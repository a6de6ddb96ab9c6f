mantafsi_test(vortex_ring_tests SOURCES VortexRingTest.cpp LIBS mantafsi_vortex LABELS verification TIMEOUT 90)
mantafsi_test(vortex_fast_vs_direct_tests SOURCES FastVsDirectTest.cpp LIBS mantafsi_vortex LABELS verification TIMEOUT 90)
mantafsi_test(vortex_leapfrog_tests SOURCES LeapfrogTest.cpp LIBS mantafsi_vortex LABELS verification TIMEOUT 180)
mantafsi_test(vortex_diffusion_tests SOURCES DiffusionTest.cpp LIBS mantafsi_vortex LABELS verification TIMEOUT 90)
