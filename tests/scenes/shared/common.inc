// shared between scenes; reached as "../shared/common.inc"
#declare Common_Color = <0.8, 0.5, 0.3>;
global_settings { assumed_gamma 1 }
light_source { <2, 4, -3> color rgb 1 }
