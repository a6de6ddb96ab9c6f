mantafsi_bench(mantafsi_panel_bench SOURCES PanelSolverBench.cpp LIBS mantafsi_panel)
target_include_directories(mantafsi_panel_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/panel)
