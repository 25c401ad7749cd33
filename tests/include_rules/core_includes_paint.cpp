// Compiled with core's include path: core is upstream of paint, so this must not compile.
#include "paint/canvas.h"

int core_includes_paint() { return 0; }
