mantafsi_test(render_tests
    SOURCES MarchingCubesTest.cpp NarrowBandSamplerTest.cpp RendererTest.cpp VtkWriterTest.cpp
            SnapshotFileTest.cpp ParticleVorticityTest.cpp
    LIBS mantafsi_render
    LABELS render
    TIMEOUT 90)
