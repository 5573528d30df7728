name: x
surfaces: []
