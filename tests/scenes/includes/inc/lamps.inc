// included from main.pov; includes a file one level deeper
#include "inc/deeper/shades.inc"
light_source { <2, 4, -3> color rgb 1 }
sky_sphere { pigment { rgb <0.4, 0.6, 1> } }
