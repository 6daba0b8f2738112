// OpenGL 3.3 core entry points. Mesa's libGL (glvnd) exports every core function, so the
// prototypes are used directly instead of a loader; GLFW is told not to include GL itself.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
