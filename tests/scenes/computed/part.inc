#declare Part_Color = <0.3, 0.8, 0.5>;
