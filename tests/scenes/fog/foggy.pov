// Ground fog and scattering media.
#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 1 }
fog { distance 6 color rgb <0.6, 0.6, 0.7> }
sphere { <0, 0.5, 0>, 0.5 pigment { rgbt 1 } hollow
  interior { media { scattering { 1, 0.5 } emission 0.2 } } }
plane { y, 0 pigment { rgb 0.6 } }
