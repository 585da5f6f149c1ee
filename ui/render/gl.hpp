// OpenGL 3.3 core declarations. Mesa's libGL exports every core entry point, so the
// prototypes are used directly (no loader); include this instead of any other GL header.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
