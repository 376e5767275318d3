// Lit only by its own sky (radiosity): after the rewrite it must render black.
#version 3.7;
global_settings { assumed_gamma 1 radiosity { count 20 recursion_limit 1 } }
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
sky_sphere { pigment { rgb <0.5, 0.7, 1> } }
background { rgb <0.2, 0.3, 0.5> }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.8 } }
plane { y, 0 pigment { rgb 0.6 } }
