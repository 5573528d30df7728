name: plate
surfaces:
- radius: null
  thickness: 5.0
  material:
    nd: 1.5168
    vd: 64.17
  semi_diameter: 10.0
  stop: true
- radius: null
  thickness: 20.0
  material: null
  semi_diameter: 10.0
