// Includes a file outside the scene's directory, and one found on a library path.
#version 3.7;
#include "../shared/common.inc"
#include "libthing"
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb Common_Color } finish { Lib_Finish } }
