// A CAD-style scene: a big include of parts with integer coordinates (millimetres) padded
// with runs of spaces, as CAD programs and city models export them (scene analysis once
// backtracked on every such number: seconds per 100 KB).
#version 3.7;
global_settings { assumed_gamma 1 }
camera {
  location <  0, 16000, -30000 >
  look_at  <  0,     0,      0 >
}
light_source { < 20000, 40000, -30000 > color rgb 1 }
#include "city_parts.inc"
object { CAD_Block }
object { CAD_Roof scale 0.5 translate < 0, -2000, 0 > }
plane { y, 0 pigment { rgb 0.7 } }
