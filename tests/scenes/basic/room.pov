// A plain y-up scene: its own sky, background, radiosity and one lamp.
#version 3.7;
#include "colors.inc"
global_settings {
  assumed_gamma 1.0
  radiosity { count 20 recursion_limit 1 }
}
camera { location <0, 1.2, -4> look_at <0, 0.6, 0> angle 50 }
sky_sphere { pigment { gradient y color_map { [0 rgb <1, 0.9, 0.8>] [1 rgb <0.2, 0.4, 1>] } } }
background { color rgb <0.5, 0.6, 0.9> }
light_source { <3, 5, -3> color rgb <1, 0.95, 0.9> }
plane { y, 0 pigment { color White * 0.7 } }
sphere { <0, 0.6, 0>, 0.6 pigment { rgb <0.8, 0.3, 0.2> } finish { diffuse 0.8 } }
