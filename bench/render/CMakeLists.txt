mantafsi_bench(render_bench SOURCES RenderBench.cpp LIBS mantafsi_render)
