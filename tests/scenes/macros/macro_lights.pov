// Lights made by a macro, a #declare'd light used in a union, a light with looks_like.
#version 3.7;
global_settings { assumed_gamma 1 }
#macro Lamp(P, C)
  light_source { P color C fade_distance 3 fade_power 1 }
#end
#declare Key_Light = light_source { <-3, 4, -3>, rgb <0.6, 0.6, 0.5> }
#declare Bulb = light_source {
  <0, 2.2, 0> color rgb 0.5
  looks_like { sphere { 0, 0.1 pigment { rgb 1 } finish { emission 1 } } }
}
camera { location <0, 1.2, -4> look_at <0, 0.6, 0> }
union {
  object { Key_Light }
  light_source { Bulb }
  sphere { <0, 0.6, 0>, 0.6 pigment { rgb <0.3, 0.3, 0.9> } }
}
Lamp(<2, 3, -2>, rgb <0.5, 0.4, 0.3>)
plane { y, 0 pigment { rgb 0.8 } }
