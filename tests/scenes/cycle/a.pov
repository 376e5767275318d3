// b.inc and c.inc include each other behind #ifndef guards: analysis must not loop.
#version 3.7;
global_settings { assumed_gamma 1 }
#include "b.inc"
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb B_Color } }
