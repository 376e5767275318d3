// An #include whose name is computed: povsky cannot follow it (warning).
#version 3.7;
global_settings { assumed_gamma 1 }
#declare Part = "part";
#include concat(Part, ".inc")
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 1 }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb Part_Color } }
