// The GL entry points, called directly (no loader): the GUI links libGL (GLVND), the
// offscreen snapshot links libOSMesa, and both export every core-profile function. Never
// link both into one process: they export the same gl* symbols.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>
