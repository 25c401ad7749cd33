// Compiled with paint's include path: session is downstream of paint (it journals strokes), so this must not
// compile.
#include "session/session.h"

int paint_includes_session() { return 0; }
