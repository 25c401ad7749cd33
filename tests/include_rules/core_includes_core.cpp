// Compiled with core's include path: core may include core (the check's control: the flags work).
#include "core/mesh.h"
#include "core/remesh.h"

int core_includes_core() { return static_cast<int>(scanpaint::Mesh{}.vertex_count()); }
