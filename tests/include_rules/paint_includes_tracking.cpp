// Compiled with paint's include path: paint may include its own headers and its DEPS' (core, io, spatial,
// tracking), transitively (the check's control).
#include "paint/canvas.h"
#include "tracking/pose.h"

int paint_includes_tracking() { return 0; }
