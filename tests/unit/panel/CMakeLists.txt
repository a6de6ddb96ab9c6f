mantafsi_test(mantafsi_panel_unit_tests
    SOURCES InfluenceTest.cpp LinearSolverTest.cpp MeshTopologyTest.cpp PanelSolverTest.cpp
            GeneratorMeshTest.cpp PanelFieldTest.cpp
    LIBS mantafsi_panel
    LABELS unit
    TIMEOUT 90)
