name: singlet
surfaces:
- id: stop
  radius: null
  thickness: 2.0
  material: null
  semi_diameter: 5.0
  stop: true
- id: '1'
  radius: 50.0
  thickness: 5.0
  material:
    glass: 123
  semi_diameter: 10.0
- id: '2'
  radius: -50.0
  thickness: 47.5362
  material: null
  semi_diameter: 10.0
