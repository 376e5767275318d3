// A #version 3.6 scene: legacy ambient (it lights surfaces under radiosity) and no
// assumed_gamma (legacy gamma handling).
#version 3.6;
global_settings { radiosity { count 20 recursion_limit 1 } }
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 1 }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } finish { ambient 0.3 diffuse 0.6 } }
plane { y, 0 pigment { rgb 0.6 } }
