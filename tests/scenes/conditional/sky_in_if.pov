// A sky chosen by #if, and a #declare'd sky_sphere used by a statement.
#version 3.7;
#declare Use_Sky = 1;
global_settings { assumed_gamma 1 }
#declare Day_Sky = sky_sphere { pigment { rgb <0.3, 0.5, 1> } }
#if (Use_Sky)
  sky_sphere { Day_Sky }
#else
  background { rgb <0.1, 0.1, 0.2> }
#end
#ifdef (Extra_Sky)
  sky_sphere { pigment { rgb 1 } }
#end
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 1 }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb 0.7 } }
