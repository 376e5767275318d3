// A z-up scene (as exported by many modelers): camera sky z, ground plane z = 0.
#version 3.7;
global_settings { assumed_gamma 1 }
camera {
  sky <0, 0, 1>
  up z right -x*4/3
  location <0, -4, 1.2>
  look_at <0, 0, 0.5>
}
light_source { <2, -3, 4> color rgb 1 }
plane { z, 0 pigment { rgb 0.7 } }
sphere { <0, 0, 0.5>, 0.5 pigment { rgb <0.9, 0.6, 0.2> } }
