mantafsi_test(vortex_ring_tests SOURCES VortexRingTest.cpp LIBS mantafsi_vortex LABELS verification TIMEOUT 90)
