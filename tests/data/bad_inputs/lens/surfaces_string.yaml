name: x
surfaces: three
