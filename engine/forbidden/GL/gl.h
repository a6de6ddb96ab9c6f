#pragma once
// The engine links no HTTP, SQL, JSON, GL or image library (SPEC 12; dependencies point one
// way: server -> engine, render -> engine types). This header shadows the real one on the
// engine's include path so that including it is a compile error, not a convention.
#error "mantafsi engine code must not include <GL/gl.h>: the engine links no HTTP, SQL, JSON or GL library"
