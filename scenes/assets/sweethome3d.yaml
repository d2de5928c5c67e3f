# rawsight's asset manifest: the Sweet Home 3D furniture models that `synth assets install`
# takes from Debian's sweethome3d-furniture package (pinned below, sha256-checked).
# Drafted by `python -m synth.library.draft`, then reviewed by hand (docs/assets.md).
# Licences: only CC-BY 3.0 and CC0 models (no GPL, no share-alike); the debian_copyright
# stanzas are the package's own copyright file, per archive.
format: 1
package:
  name: sweethome3d-furniture
  version: 1.8-1
  deb: sweethome3d-furniture_1.8-1_all.deb
  sha256: 3ccb90c63f9525e887a767b9cd5c8b6933b8b6b2973a615a5359ee68a2118668
licences:
  CC-BY-3.0:
    name: Creative Commons Attribution 3.0 Unported
    url: https://creativecommons.org/licenses/by/3.0/
    attribution: true
  CC-BY-3.0-US:
    name: Creative Commons Attribution 3.0 United States
    url: https://creativecommons.org/licenses/by/3.0/us/
    attribution: true
  CC0-1.0:
    name: Creative Commons Zero 1.0 (public domain dedication)
    url: https://creativecommons.org/publicdomain/zero/1.0/
    attribution: false
debian_copyright:
- files: KatorLegaz/*
  copyright: 2003-2008, Andrew Kator & Jennifer Legaz
  license: CC-BY-3.0-US
- files: Reallusion/*
  copyright: 2008-2011, Reallusion <http://www.reallusion.com>
  license: CC-BY-3.0-US
- files: Scopia/*
  copyright: 2010-2012, Scopia Visual Interfaces Systems, s.l. <http://www.scopia.es>
  license: CC-BY-3.0
- files: BlendSwap-CC-BY/*
  copyright: The BlendSwap contributors
  license: CC-BY-3.0
- files: BlendSwap-CC-0/*
  copyright: 2014, Emmanuel PUYBARET eTeks <info@eteks.com> and other contributors
  license: CC0-1.0
assets:
- id: sh3d/blendswap-cc-by/fordFocus
  name: Ford Focus
  class: car
  kind: sedan
  archive: BlendSwap-CC-BY.sh3f
  model: blendswap-cc-by/fordFocus/fordFocus.obj
  catalog_id: Blend Swap CC-BY#fordFocus
  creator: Ruff
  licence: CC-BY-3.0
  attribution: '"Ford Focus" by Ruff (Blend Swap; converted by Emmanuel Puybaret / eTeks), Creative Commons
    Attribution 3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture
    library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.045, 1.551, 4.358]
  rotation: null
  mesh_extent: [204.47511, 155.07047, 435.81606]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 65969
  parts:
    black_glossy: {role: trim, kind: plastic, color: [0.0265, 0.0265, 0.0265], texture: false}
    black_rubber: {role: tyre, kind: rubber, color: [0.0282, 0.0282, 0.0282], texture: false}
    blue_gradient: {role: trim, kind: plastic, color: [0.1, 0.1, 0.4], texture: false}
    carPaint: {role: body, kind: paint, color: [0.21, 0.26, 0.42], texture: false}
    chrome: {role: fixed, kind: chrome, color: [0.91, 0.91, 0.91], texture: false}
    chrome_dark: {role: fixed, kind: chrome, color: [0.64, 0.64, 0.64], texture: false}
    chrome_matte: {role: fixed, kind: chrome, color: [0.91, 0.91, 0.91], texture: false}
    glass: {role: glass, kind: glass, color: [0.4952, 0.5638, 0.684], texture: false}
    glass_red: {role: taillight, kind: plastic, color: [0.684, 0.1053, 0.1053], texture: false}
    gray_darkMatte: {role: trim, kind: plastic, color: [0.19, 0.19, 0.19], texture: false}
    white: {role: trim, kind: plastic, color: [0.64, 0.64, 0.64], texture: false}
    yellow_chrome: {role: fixed, kind: chrome, color: [0.684, 0.3486, 0.0469], texture: false}
- id: sh3d/katorlegaz/concept-sedan-01v1
  name: Concept Sedan 01
  class: car
  kind: sedan
  archive: KatorLegaz.sh3f
  model: katorlegaz/concept-sedan-01v1/concept-sedan-01v1.obj
  catalog_id: Kator Legaz#concept-sedan-01v1
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Concept Sedan 01" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0
    United States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.911, 1.55, 4.711]
  rotation: null
  mesh_extent: [10.41996, 8.45085, 25.68661]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 25428
  parts:
    Black_matte: {role: trim, kind: plastic, color: [0.0, 0.0, 0.0], texture: false}
    Car: {role: body, kind: paint, color: [0.8, 0.0, 0.0], texture: false}
    Chrome: {role: fixed, kind: chrome, color: [0.28, 0.28, 0.28], texture: false}
    Glass: {role: glass, kind: glass, color: [0.48, 0.48, 0.56], texture: false}
    Headlights: {role: headlight, kind: plastic, color: [0.72, 0.72, 0.8], texture: false}
    Interior: {role: interior, kind: matte, color: [0.24, 0.24, 0.24], texture: false}
    Mirror: {role: fixed, kind: chrome, color: [0.28, 0.28, 0.28], texture: false}
    Reflector: {role: trim, kind: plastic, color: [0.56, 0.56, 0.56], texture: false}
    Taillights: {role: taillight, kind: plastic, color: [0.8, 0.0, 0.0], texture: false}
    Tire_Rubber: {role: tyre, kind: rubber, color: [0.08, 0.08, 0.08], texture: false}
    Turn_signals: {role: glass, kind: glass, color: [0.8, 0.8, 0.0], texture: false}
- id: sh3d/katorlegaz/concept-sedan-01v2
  name: Concept Sedan 01
  class: car
  kind: sedan
  archive: KatorLegaz.sh3f
  model: katorlegaz/concept-sedan-01v2/concept-sedan-01v2.obj
  catalog_id: Kator Legaz#concept-sedan-01v2
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Concept Sedan 01" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0
    United States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.849, 1.55, 4.559]
  rotation: null
  mesh_extent: [10.41996, 8.45085, 25.68661]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 26356
  parts:
    Black_matte: {role: trim, kind: plastic, color: [0.0, 0.0, 0.0], texture: false}
    Car: {role: body, kind: paint, color: [0.8, 0.0, 0.0], texture: false}
    Chrome: {role: fixed, kind: chrome, color: [0.28, 0.28, 0.28], texture: false}
    Glass: {role: glass, kind: glass, color: [0.48, 0.48, 0.56], texture: false}
    Headlights: {role: headlight, kind: plastic, color: [0.72, 0.72, 0.8], texture: false}
    Interior: {role: interior, kind: matte, color: [0.24, 0.24, 0.24], texture: false}
    Mirror: {role: fixed, kind: chrome, color: [0.28, 0.28, 0.28], texture: false}
    Reflector: {role: trim, kind: plastic, color: [0.56, 0.56, 0.56], texture: false}
    Taillights: {role: taillight, kind: plastic, color: [0.8, 0.0, 0.0], texture: false}
    Tire_Rubber: {role: tyre, kind: rubber, color: [0.08, 0.08, 0.08], texture: false}
    Turn_signals: {role: glass, kind: glass, color: [0.8, 0.8, 0.0], texture: false}
- id: sh3d/katorlegaz/VW-new-beetle
  name: VW new beetle
  class: car
  kind: small
  archive: KatorLegaz.sh3f
  model: katorlegaz/VW-new-beetle/VW-new-beetle.obj
  catalog_id: Kator Legaz#VW-new-beetle
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"VW new beetle" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0 United
    States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.936, 1.545, 4.091]
  rotation: null
  mesh_extent: [12.34893, 9.85261, 26.09173]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 34567
  parts:
    GLASS: {role: glass, kind: glass, color: [0.4, 0.4389, 0.4444], texture: false}
    GLASS_brake_light: {role: taillight, kind: plastic, color: [1.0, 0.0, 0.0], texture: false}
    GLASS_brake_light2: {role: taillight, kind: plastic, color: [1.0, 0.0, 0.0], texture: false}
    GLASS_car_defroster: {role: glass, kind: glass, color: [0.0, 0.4375, 0.5], texture: false}
    GLASS_car_window: {role: glass, kind: glass, color: [0.0, 0.2187, 0.25], texture: false}
    GLASS_headlights: {role: headlight, kind: plastic, color: [0.45, 0.4937, 0.5], texture: false}
    GLASS_lens: {role: glass, kind: glass, color: [0.45, 0.4937, 0.5], texture: false}
    GLASS_mirror: {role: fixed, kind: chrome, color: [0.5609, 0.5609, 0.7999], texture: false}
    GLASS_parking_light: {role: glass, kind: glass, color: [1.0, 0.0, 0.0], texture: false}
    GLASS_turn_signal2: {role: glass, kind: glass, color: [0.9, 0.8999, 1.0], texture: false}
    GLASS_turn_signals: {role: glass, kind: glass, color: [1.0, 0.5, 0.0], texture: false}
    GLASS_turn_signals3: {role: glass, kind: glass, color: [1.0, 0.5, 0.0], texture: false}
    IMAGE_license_plate: {role: plate, kind: matte, color: [1.0, 1.0, 1.0], texture: false}
    METAL_aluminum: {role: fixed, kind: chrome, color: [0.56, 0.56, 0.56], texture: false}
    METAL_chrome: {role: fixed, kind: chrome, color: [0.8, 0.8, 0.8], texture: false}
    PAINT_black: {role: trim, kind: plastic, color: [0.16, 0.16, 0.16], texture: false}
    PAINT_yellow: {role: body, kind: paint, color: [0.8, 0.68, 0.0], texture: false}
    PLASTIC_black: {role: trim, kind: plastic, color: [0.16, 0.16, 0.16], texture: false}
    PLASTIC_black_vent: {role: trim, kind: plastic, color: [0.16, 0.16, 0.16], texture: false}
    RUBBER: {role: tyre, kind: rubber, color: [0.1717, 0.1717, 0.1717], texture: false}
    RUBBER_tread: {role: tyre, kind: rubber, color: [0.1717, 0.1717, 0.1717], texture: false}
    shadeless_black: {role: trim, kind: plastic, color: [0.1, 0.1, 0.1], texture: false}
- id: sh3d/scopia/seat_leon
  name: Seat Leon
  class: car
  kind: sedan
  archive: Scopia.sh3f
  model: scopia/seat_leon/seat_leon.obj
  catalog_id: Scopia#seat_leon
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Seat Leon" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.924, 1.46, 4.195]
  rotation: null
  mesh_extent: [2.27144, 1.72371, 4.95244]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 12224
  parts:
    asientos: {role: interior, kind: matte, color: [0.126, 0.126, 0.126], texture: false}
    chapa_roja: {role: body, kind: paint, color: [0.5373, 0.1919, 0.2402], texture: false}
    cristales: {role: glass, kind: glass, color: [0.0834, 0.0825, 0.2405], texture: false}
    faros_blan_back: {role: headlight, kind: plastic, color: [0.6419, 0.6419, 0.6419], texture: false}
    faros_blancos_faro1_leon.jpg: {role: headlight, kind: plastic, color: [0.0685, 0.0697, 0.0718], texture: true}
    faros_rojos: {role: taillight, kind: plastic, color: [0.7604, 0.0727, 0.0727], texture: false}
    llantas: {role: rim, kind: metal, color: [0.0598, 0.06, 0.0621], texture: true}
    marca: {role: fixed, kind: matte, color: [0.0252, 0.0253, 0.0262], texture: true}
    neumaticos: {role: tyre, kind: rubber, color: [0.1539, 0.1394, 0.1415], texture: false}
    plastico_negro: {role: trim, kind: plastic, color: [0.1957, 0.1957, 0.1957], texture: false}
- id: sh3d/scopia/peugeot-308
  name: Peugeot 308 CC
  class: car
  kind: sedan
  archive: Scopia.sh3f
  model: scopia/peugeot-308/peugeot-308.obj
  catalog_id: Scopia#peugeot-308
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Peugeot 308 CC" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons
    Attribution 3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture
    library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.1, 1.389, 4.44]
  rotation: null
  mesh_extent: [209.99451, 138.86132, 444.00246]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 3298
  parts:
    air-inlet: {role: fixed, kind: matte, color: [0.0372, 0.0367, 0.0369], texture: true}
    beige-column: {role: interior, kind: matte, color: [0.6591, 0.6738, 0.57], texture: false}
    black-plastics: {role: trim, kind: plastic, color: [0.0418, 0.0418, 0.0418], texture: false}
    brand: {role: fixed, kind: plastic, color: [0.4327, 0.4274, 0.4294], texture: true}
    car-number: {role: plate, kind: matte, color: [0.8, 0.8, 0.8], texture: false}
    color-exterior: {role: body, kind: paint, color: [0.8, 0.8, 0.8], texture: false}
    color_inside: {role: interior, kind: matte, color: [0.233, 0.233, 0.233], texture: false}
    color_seats: {role: interior, kind: matte, color: [0.4575, 0.4575, 0.4575], texture: false}
    esteering_wheel: {role: interior, kind: matte, color: [0.1282, 0.1282, 0.1282], texture: false}
    floor: {role: interior, kind: matte, color: [0.0176, 0.0176, 0.0176], texture: false}
    front-lights: {role: headlight, kind: plastic, color: [0.3777, 0.373, 0.3748], texture: true}
    glass: {role: glass, kind: glass, color: [0.1837, 0.1842, 0.2191], texture: false}
    rear-lights: {role: taillight, kind: plastic, color: [0.2688, 0.0037, 0.0051], texture: true}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [1.0, 1.0, 1.0], texture: false}
    tires: {role: tyre, kind: rubber, color: [0.0614, 0.0607, 0.061], texture: true}
    wheels: {role: rim, kind: metal, color: [0.4237, 0.4185, 0.4205], texture: true}
- id: sh3d/scopia/renault-scenic
  name: Renault Scenic
  class: car
  kind: van
  archive: Scopia.sh3f
  model: scopia/renault-scenic/renault-scenic.obj
  catalog_id: Scopia#renault-scenic
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Renault Scenic" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons
    Attribution 3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture
    library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.127, 1.962, 4.262]
  rotation: null
  mesh_extent: [212.65295, 196.21587, 426.17601]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 3654
  parts:
    back-lights: {role: taillight, kind: plastic, color: [0.3309, 0.017, 0.0102], texture: true}
    black-plastic: {role: trim, kind: plastic, color: [0.0835, 0.0835, 0.0835], texture: false}
    black-plastic2: {role: trim, kind: plastic, color: [0.0111, 0.0111, 0.0111], texture: false}
    black-textured: {role: fixed, kind: matte, color: [0.012, 0.0117, 0.0086], texture: true}
    color-beige-green: {role: body, kind: paint, color: [0.2497, 0.2341, 0.1203], texture: true}
    dark-glass: {role: glass, kind: glass, color: [0.0521, 0.0585, 0.0697], texture: false}
    front-lights: {role: headlight, kind: plastic, color: [0.4136, 0.4007, 0.2954], texture: true}
    glass: {role: glass, kind: glass, color: [0.0492, 0.0539, 0.0477], texture: true}
    plate: {role: plate, kind: matte, color: [1.0, 1.0, 1.0], texture: false}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [1.0, 1.0, 1.0], texture: false}
    tires: {role: tyre, kind: rubber, color: [0.0376, 0.0364, 0.0268], texture: true}
    wheels: {role: rim, kind: metal, color: [0.2497, 0.2341, 0.1203], texture: true}
- id: sh3d/scopia/suv
  name: SUV
  class: car
  kind: suv
  archive: Scopia.sh3f
  model: scopia/suv/suv.obj
  catalog_id: Scopia#suv
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"SUV" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.091, 1.627, 4.631]
  rotation: null
  mesh_extent: [209.13293, 162.65418, 463.11052]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 3142
  parts:
    blackplastics: {role: trim, kind: plastic, color: [0.0051, 0.0051, 0.0051], texture: false}
    chromes: {role: fixed, kind: chrome, color: [0.3975, 0.3975, 0.3975], texture: false}
    doorlines: {role: trim, kind: plastic, color: [0.0282, 0.0282, 0.0282], texture: false}
    firstcolor: {role: body, kind: paint, color: [0.4306, 0.4306, 0.4306], texture: false}
    glass: {role: glass, kind: glass, color: [0.2487, 0.2487, 0.2487], texture: false}
    holes: {role: trim, kind: plastic, color: [0.0252, 0.0252, 0.0252], texture: false}
    interior: {role: interior, kind: matte, color: [0.0163, 0.0163, 0.0163], texture: false}
    lowparts: {role: trim, kind: plastic, color: [0.0176, 0.0176, 0.0176], texture: false}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [0.8, 0.8, 0.8], texture: false}
    textured: {role: fixed, kind: matte, color: [0.08, 0.0691, 0.0717], texture: true}
    tires: {role: tyre, kind: rubber, color: [0.0039, 0.0039, 0.0039], texture: false}
- id: sh3d/scopia/chevrolet
  name: Chevrolet
  class: car
  kind: sedan
  archive: Scopia.sh3f
  model: scopia/chevrolet/chevrolet.obj
  catalog_id: Scopia#chevrolet
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Chevrolet" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.1015, 1.211, 4.457]
  rotation: null
  mesh_extent: [210.1524, 121.07964, 445.65289]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 2870
  parts:
    blackplastic: {role: trim, kind: plastic, color: [0.0107, 0.0107, 0.0107], texture: false}
    firstcolor: {role: body, kind: paint, color: [0.8, 0.0, 0.0], texture: false}
    glass: {role: glass, kind: glass, color: [0.2487, 0.2487, 0.2487], texture: false}
    glassfocus: {role: glass, kind: glass, color: [0.366, 0.366, 0.366], texture: false}
    holes: {role: trim, kind: plastic, color: [0.0252, 0.0252, 0.0252], texture: false}
    interior: {role: interior, kind: matte, color: [0.0163, 0.0163, 0.0163], texture: false}
    lowparts: {role: trim, kind: plastic, color: [0.0176, 0.0176, 0.0176], texture: false}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [0.64, 0.64, 0.64], texture: false}
    textured: {role: fixed, kind: matte, color: [0.0971, 0.0826, 0.0861], texture: true}
    tires: {role: tyre, kind: rubber, color: [0.0039, 0.0039, 0.0039], texture: false}
- id: sh3d/scopia/van
  name: Van
  class: car
  kind: van
  archive: Scopia.sh3f
  model: scopia/van/van.obj
  catalog_id: Scopia#van
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Van" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.405, 2.565, 5.958]
  rotation: null
  mesh_extent: [240.47211, 256.47372, 595.84962]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 3115
  parts:
    blackplastics: {role: trim, kind: plastic, color: [0.0051, 0.0051, 0.0051], texture: false}
    firstcolor: {role: body, kind: paint, color: [0.64, 0.64, 0.64], texture: false}
    glass: {role: glass, kind: glass, color: [0.2487, 0.2487, 0.2487], texture: false}
    interior: {role: interior, kind: matte, color: [0.008, 0.008, 0.008], texture: false}
    lowparts: {role: trim, kind: plastic, color: [0.0058, 0.0058, 0.0058], texture: false}
    redlights: {role: taillight, kind: plastic, color: [0.4652, 0.0024, 0.0006], texture: false}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [0.64, 0.64, 0.64], texture: false}
    textured: {role: fixed, kind: matte, color: [0.1058, 0.0877, 0.089], texture: true}
    tires: {role: tyre, kind: rubber, color: [0.0039, 0.0039, 0.0039], texture: false}
    whiteglass: {role: glass, kind: glass, color: [0.64, 0.64, 0.64], texture: false}
- id: sh3d/scopia/smart-car
  name: Smart car
  class: car
  kind: small
  archive: Scopia.sh3f
  model: scopia/smart-car/smart-car.obj
  catalog_id: Scopia#smart-car
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Smart car" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.708, 1.546, 2.528]
  rotation: null
  mesh_extent: [170.80058, 154.5868, 252.8224]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 3730
  parts:
    back-lights: {role: taillight, kind: plastic, color: [0.64, 0.0048, 0.0022], texture: false}
    black-glass: {role: glass, kind: glass, color: [0.0064, 0.0064, 0.0064], texture: false}
    black-rubber: {role: tyre, kind: rubber, color: [0.0122, 0.0122, 0.0122], texture: false}
    brand: {role: trim, kind: plastic, color: [0.4741, 0.4741, 0.4741], texture: false}
    dark-plastic-low: {role: trim, kind: plastic, color: [0.055, 0.055, 0.055], texture: false}
    dark-roof: {role: trim, kind: plastic, color: [0.0282, 0.0282, 0.0282], texture: false}
    first-color: {role: body, kind: paint, color: [0.1864, 0.1864, 0.1864], texture: false}
    glass: {role: glass, kind: glass, color: [0.3603, 0.3641, 0.3757], texture: false}
    grey-light: {role: glass, kind: glass, color: [0.5391, 0.5391, 0.5391], texture: false}
    second-color: {role: body, kind: paint, color: [0.7357, 0.7357, 0.7357], texture: false}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [0.8, 0.8, 0.8], texture: false}
    textured: {role: fixed, kind: matte, color: [0.2076, 0.2086, 0.2059], texture: true}
    wheels-rubber: {role: tyre, kind: rubber, color: [0.0047, 0.0047, 0.0047], texture: false}
- id: sh3d/reallusion/female01
  name: Female
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/female01/female01.obj
  catalog_id: Reallusion#female01
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Female" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.466, 1.655, 0.455]
  rotation: null
  mesh_extent: [46.6, 165.5, 45.5]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 14352
  parts:
    '1': {role: fixed, kind: cloth, color: [0.4049, 0.1338, 0.1147], texture: true}
    '11': {role: fixed, kind: cloth, color: [0.129, 0.0275, 0.0099], texture: true}
    '5': {role: fixed, kind: cloth, color: [0.425, 0.2102, 0.1533], texture: true}
    '6': {role: fixed, kind: matte, color: [1.0, 1.0, 1.0], texture: false}
- id: sh3d/reallusion/female02
  name: Female
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/female02/female02.obj
  catalog_id: Reallusion#female02
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Female" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.53, 1.682, 0.452]
  rotation: null
  mesh_extent: [53.04129, 168.21582, 45.24926]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 12466
  parts:
    '1': {role: fixed, kind: cloth, color: [0.1359, 0.0815, 0.0574], texture: true}
    '10': {role: fixed, kind: cloth, color: [0.0682, 0.0249, 0.0052], texture: true}
    '2': {role: fixed, kind: cloth, color: [0.3367, 0.1626, 0.0982], texture: true}
    '3': {role: fixed, kind: matte, color: [1.0, 1.0, 1.0], texture: false}
- id: sh3d/reallusion/female03
  name: Female
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/female03/female03.obj
  catalog_id: Reallusion#female03
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Female" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.52, 1.625, 0.493]
  rotation: null
  mesh_extent: [51.96867, 162.47441, 49.31958]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 14210
  parts:
    '1': {role: fixed, kind: cloth, color: [0.1315, 0.0688, 0.0567], texture: true}
    '13': {role: fixed, kind: cloth, color: [0.0682, 0.0249, 0.0052], texture: true}
    '2': {role: fixed, kind: cloth, color: [0.2997, 0.1386, 0.087], texture: true}
    '3': {role: fixed, kind: matte, color: [1.0, 1.0, 1.0], texture: false}
- id: sh3d/reallusion/male01
  name: Male
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/male01/male01.obj
  catalog_id: Reallusion#male01
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Male" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.61, 1.862, 0.404]
  rotation: null
  mesh_extent: [61.01684, 186.18863, 40.35842]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 9136
  parts:
    '1': {role: fixed, kind: cloth, color: [0.1084, 0.1269, 0.1853], texture: true}
    '10': {role: fixed, kind: cloth, color: [0.0578, 0.027, 0.0159], texture: true}
    '2': {role: fixed, kind: cloth, color: [0.2579, 0.1009, 0.0596], texture: true}
    '27': {role: fixed, kind: cloth, color: [0.1122, 0.0969, 0.093], texture: true}
    '3': {role: fixed, kind: matte, color: [1.0, 1.0, 1.0], texture: false}
- id: sh3d/reallusion/male02
  name: Male
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/male02/male02.obj
  catalog_id: Reallusion#male02
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Male" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.806, 1.825, 0.429]
  rotation: null
  mesh_extent: [80.35107, 182.49733, 42.94176]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 10008
  parts:
    '1': {role: fixed, kind: cloth, color: [0.0661, 0.054, 0.0521], texture: true}
    '2': {role: fixed, kind: cloth, color: [0.3579, 0.1503, 0.0862], texture: true}
    '3': {role: fixed, kind: matte, color: [1.0, 1.0, 1.0], texture: false}
    '6': {role: fixed, kind: cloth, color: [0.1361, 0.066, 0.0324], texture: true}
- id: sh3d/reallusion/male03
  name: Male
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/male03/male03.obj
  catalog_id: Reallusion#male03
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Male" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.557, 1.84, 0.391]
  rotation: null
  mesh_extent: [55.7, 184.0, 39.1]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 9782
  parts:
    '1': {role: fixed, kind: cloth, color: [0.1852, 0.1169, 0.1124], texture: true}
    '11': {role: fixed, kind: cloth, color: [0.2331, 0.1464, 0.0818], texture: true}
    '3': {role: fixed, kind: cloth, color: [0.3191, 0.1184, 0.0619], texture: true}
    '4': {role: fixed, kind: matte, color: [1.0, 1.0, 1.0], texture: false}
- id: sh3d/reallusion/boyStanding
  name: Boy
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/boyStanding/boyStanding.obj
  catalog_id: Reallusion#boyStanding
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Boy" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.569, 1.618, 0.31]
  rotation: null
  mesh_extent: [56.87261, 161.75921, 31.06839]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 17000
  parts:
    RL_Hair.002: {role: fixed, kind: cloth, color: [0.038, 0.0258, 0.0179], texture: true}
    RL_Hair.002_Boy_Standing_35.jpg: {role: fixed, kind: cloth, color: [0.038, 0.0258, 0.0179], texture: true}
    RL_Iris.002: {role: fixed, kind: cloth, color: [0.2139, 0.1376, 0.1022], texture: true}
    RL_Iris00.002: {role: fixed, kind: cloth, color: [0.2128, 0.1401, 0.1029], texture: true}
    RL_Lower.002: {role: fixed, kind: cloth, color: [0.041, 0.041, 0.0416], texture: true}
    RL_Shoes.002: {role: fixed, kind: cloth, color: [0.0505, 0.037, 0.0311], texture: true}
    RL_Skin.002: {role: fixed, kind: cloth, color: [0.2412, 0.1301, 0.0858], texture: true}
    RL_Skin00.002: {role: fixed, kind: cloth, color: [0.2314, 0.1244, 0.0787], texture: true}
    RL_Skin01.002: {role: fixed, kind: cloth, color: [0.2412, 0.1301, 0.0858], texture: true}
    RL_Skin02.002: {role: fixed, kind: cloth, color: [0.258, 0.1544, 0.106], texture: true}
    RL_Upper.002: {role: fixed, kind: cloth, color: [0.0373, 0.0242, 0.0197], texture: true}
    Skin.002: {role: fixed, kind: cloth, color: [0.2412, 0.1301, 0.0858], texture: true}
- id: sh3d/reallusion/girlStanding
  name: Girl
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/girlStanding/girlStanding.obj
  catalog_id: Reallusion#girlStanding
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Girl" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.41, 1.561, 0.315]
  rotation: null
  mesh_extent: [41.03589, 156.12211, 31.50505]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 18424
  parts:
    RL_Hair.001: {role: fixed, kind: cloth, color: [0.0501, 0.0156, 0.0009], texture: true}
    RL_Iris.001: {role: fixed, kind: cloth, color: [0.1529, 0.0806, 0.0611], texture: true}
    RL_Iris00.001: {role: fixed, kind: cloth, color: [0.1901, 0.1209, 0.1061], texture: true}
    RL_Lower.001: {role: fixed, kind: cloth, color: [0.0165, 0.0155, 0.0217], texture: true}
    RL_Shoes.001: {role: fixed, kind: cloth, color: [0.1854, 0.1731, 0.1788], texture: true}
    RL_Skin.001: {role: fixed, kind: cloth, color: [0.3251, 0.1984, 0.1589], texture: true}
    RL_Skin00.001: {role: fixed, kind: cloth, color: [0.2657, 0.1391, 0.1071], texture: true}
    RL_Skin01.001: {role: fixed, kind: cloth, color: [0.2831, 0.1579, 0.1156], texture: true}
    RL_Skin02.001: {role: fixed, kind: cloth, color: [0.2657, 0.1391, 0.1071], texture: true}
    RL_Upper.001: {role: fixed, kind: cloth, color: [0.0765, 0.1126, 0.1623], texture: true}
- id: sh3d/reallusion/holdingMale01
  name: Holding male
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/holdingMale01/holdingMale01.obj
  catalog_id: Reallusion#holdingMale01
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Holding male" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0 United
    States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.627, 1.847, 0.593]
  rotation: null
  mesh_extent: [62.69204, 184.72098, 59.27466]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 5189
  parts:
    08-Default: {role: fixed, kind: cloth, color: [0.1428, 0.1049, 0.0826], texture: true}
    Default: {role: fixed, kind: matte, color: [0.64, 0.0, 0.0], texture: false}
    hair: {role: fixed, kind: cloth, color: [0.1879, 0.1182, 0.0659], texture: true}
    hrad: {role: fixed, kind: cloth, color: [0.2574, 0.0959, 0.0499], texture: true}
- id: sh3d/reallusion/holdingFemale01
  name: Holding female
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/holdingFemale01/holdingFemale01.obj
  catalog_id: Reallusion#holdingFemale01
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Holding female" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0
    United States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.435, 1.665, 0.517]
  rotation: null
  mesh_extent: [43.47363, 166.46813, 51.68769]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 7061
  parts:
    01-Default: {role: fixed, kind: cloth, color: [0.069, 0.0254, 0.0053], texture: true}
    02-Default: {role: fixed, kind: cloth, color: [0.3393, 0.1647, 0.0993], texture: true}
    03-Default: {role: fixed, kind: cloth, color: [0.1521, 0.1135, 0.0984], texture: true}
- id: sh3d/reallusion/holdingFemale02
  name: Holding female
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/holdingFemale02/holdingFemale02.obj
  catalog_id: Reallusion#holdingFemale02
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Holding female" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0
    United States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.676, 1.655, 0.568]
  rotation: null
  mesh_extent: [67.64518, 165.47353, 56.78119]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 7061
  parts:
    01-Default: {role: fixed, kind: cloth, color: [0.069, 0.0254, 0.0053], texture: true}
    02-Default: {role: fixed, kind: cloth, color: [0.3394, 0.1646, 0.0993], texture: true}
    03-Default: {role: fixed, kind: cloth, color: [0.1177, 0.0747, 0.058], texture: true}
- id: sh3d/reallusion/holdingFemale03
  name: Holding female
  class: person
  kind: standing
  archive: Reallusion.sh3f
  model: reallusion/holdingFemale03/holdingFemale03.obj
  catalog_id: Reallusion#holdingFemale03
  creator: Reallusion
  licence: CC-BY-3.0-US
  attribution: '"Holding female" by Reallusion (www.reallusion.com), Creative Commons Attribution 3.0
    United States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.579, 1.662, 0.454]
  rotation: null
  mesh_extent: [57.87251, 166.20649, 45.43782]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 7354
  parts:
    01-Default: {role: fixed, kind: cloth, color: [0.3811, 0.1779, 0.1446], texture: true}
    Material#25: {role: fixed, kind: cloth, color: [0.3018, 0.1401, 0.0877], texture: true}
    Material#26: {role: fixed, kind: cloth, color: [0.069, 0.0254, 0.0053], texture: true}
- id: sh3d/katorlegaz/female-01-casual-clothing
  name: Female
  class: person
  kind: standing
  archive: KatorLegaz.sh3f
  model: katorlegaz/female-01-casual-clothing/female-01-casual-clothing.obj
  catalog_id: Kator Legaz#female-01-casual-clothing
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Female" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.475, 1.7, 0.371]
  rotation: null
  mesh_extent: [3.16474, 11.31719, 2.46913]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 35228
  parts:
    Steph_shirt: {role: top, kind: cloth, color: [0.8, 0.4, 0.4], texture: false}
    Steph_skirt: {role: bottom, kind: cloth, color: [0.2, 0.2, 0.4], texture: false}
    cornea: {role: fixed, kind: matte, color: [0.0, 0.0, 0.0], texture: false}
    eyeball: {role: fixed, kind: matte, color: [1.0, 0.9999, 0.9999], texture: false}
    gums: {role: fixed, kind: matte, color: [0.6622, 0.1874, 0.1874], texture: false}
    hair: {role: hair, kind: cloth, color: [0.3695, 0.2573, 0.1401], texture: false}
    hair_grey: {role: hair, kind: cloth, color: [0.3695, 0.3568, 0.3434], texture: false}
    iris: {role: fixed, kind: matte, color: [0.0001, 0.21, 0.7], texture: false}
    lips: {role: skin, kind: skin, color: [0.8, -0.0, 0.0], texture: false}
    shadeless_black: {role: fixed, kind: matte, color: [0.0001, 0.0001, 0.0001], texture: false}
    shadeless_black.001: {role: fixed, kind: matte, color: [0.0001, 0.0001, 0.0001], texture: false}
    shoe_leather: {role: shoes, kind: rubber, color: [0.16, 0.16, 0.16], texture: false}
    skin: {role: skin, kind: skin, color: [0.64, 0.528, 0.416], texture: false}
    teeth: {role: fixed, kind: matte, color: [1.0, 1.0, 0.8], texture: false}
- id: sh3d/katorlegaz/male-01-suit
  name: Male
  class: person
  kind: standing
  archive: KatorLegaz.sh3f
  model: katorlegaz/male-01-suit/male-01-suit.obj
  catalog_id: Kator Legaz#male-01-suit
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Male" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0 United States
    (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library (Debian
    package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.559, 1.85, 0.413]
  rotation: null
  mesh_extent: [3.70054, 12.25387, 2.73911]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 32630
  parts:
    cornea: {role: fixed, kind: matte, color: [0.0, 0.0, 0.0], texture: false}
    eyeball: {role: fixed, kind: matte, color: [1.0, 0.9999, 0.9999], texture: false}
    gums: {role: fixed, kind: matte, color: [0.6622, 0.1874, 0.1874], texture: false}
    hair_Chris: {role: hair, kind: cloth, color: [0.3269, 0.2504, 0.1839], texture: false}
    iris: {role: fixed, kind: matte, color: [0.0001, 0.21, 0.7], texture: false}
    lips2: {role: skin, kind: skin, color: [0.48, 0.396, 0.312], texture: false}
    shadeless_black: {role: fixed, kind: matte, color: [0.0001, 0.0001, 0.0001], texture: false}
    shirt: {role: top, kind: cloth, color: [0.8, 0.8, 0.8], texture: false}
    shoe_leather: {role: shoes, kind: rubber, color: [0.16, 0.16, 0.16], texture: false}
    skin: {role: skin, kind: skin, color: [0.64, 0.528, 0.416], texture: false}
    suit: {role: top, kind: cloth, color: [0.164, 0.164, 0.2227], texture: false}
    teeth: {role: fixed, kind: matte, color: [1.0, 1.0, 0.8], texture: false}
    tie: {role: top, kind: cloth, color: [0.36, 0.36, 0.36], texture: false}
- id: sh3d/scopia/mannequinMale
  name: Mannequin male
  class: person
  kind: standing
  archive: Scopia.sh3f
  model: scopia/mannequinMale/mannequinMale.obj
  catalog_id: Scopia#mannequinMale
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Mannequin male" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons
    Attribution 3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture
    library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.713, 1.884, 0.342]
  rotation: null
  mesh_extent: [71.3052, 188.4482, 34.201]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 16407
  parts:
    EyeIris: {role: fixed, kind: cloth, color: [0.0603, 0.0205, 0.0059], texture: true}
    EyeWhite: {role: fixed, kind: cloth, color: [0.4952, 0.4586, 0.4444], texture: true}
    Eyepupil: {role: fixed, kind: cloth, color: [0.0053, 0.0049, 0.0048], texture: true}
    FaceSkin: {role: fixed, kind: cloth, color: [0.3337, 0.0744, 0.0285], texture: true}
    FootNails: {role: fixed, kind: skin, color: [0.5784, 0.2741, 0.169], texture: false}
    FootSkin: {role: fixed, kind: skin, color: [0.5211, 0.2476, 0.153], texture: false}
    HairDark: {role: fixed, kind: cloth, color: [0.0006, 0.0001, 0.0], texture: true}
    HandNails: {role: fixed, kind: skin, color: [0.5987, 0.2835, 0.1747], texture: false}
    Hands: {role: fixed, kind: skin, color: [0.5211, 0.2476, 0.153], texture: false}
    HandsWrists: {role: fixed, kind: skin, color: [0.5211, 0.2476, 0.153], texture: false}
    LegsSkin: {role: fixed, kind: skin, color: [0.5211, 0.2476, 0.153], texture: false}
    Lips: {role: fixed, kind: cloth, color: [0.3337, 0.0744, 0.0285], texture: true}
    NeckSkin: {role: fixed, kind: cloth, color: [0.3351, 0.0755, 0.0289], texture: true}
    Pants: {role: fixed, kind: cloth, color: [0.0936, 0.2197, 0.4569], texture: false}
    PantsShorts: {role: fixed, kind: cloth, color: [0.0936, 0.2197, 0.4569], texture: false}
    Shirt: {role: fixed, kind: cloth, color: [0.7037, 0.7037, 0.7037], texture: false}
    ShirtSleeve: {role: fixed, kind: cloth, color: [0.7037, 0.7037, 0.7037], texture: false}
    ShoesBlackLine: {role: fixed, kind: rubber, color: [0.0522, 0.0522, 0.0522], texture: false}
    ShoesInsole: {role: fixed, kind: rubber, color: [1.0, 1.0, 1.0], texture: false}
    ShoesSole: {role: fixed, kind: cloth, color: [0.4041, 0.3225, 0.3007], texture: true}
    ShoesTexture: {role: fixed, kind: cloth, color: [0.0014, 0.0188, 0.1156], texture: true}
    ShoesWhiteLaces: {role: fixed, kind: rubber, color: [1.0, 1.0, 1.0], texture: false}
    Socks: {role: fixed, kind: rubber, color: [0.6393, 0.6393, 0.6393], texture: false}
- id: sh3d/scopia/mannequinBrunette
  name: Mannequin female
  class: person
  kind: standing
  archive: Scopia.sh3f
  model: scopia/mannequinBrunette/mannequinBrunette.obj
  catalog_id: Scopia#mannequinBrunette
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Mannequin female" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons
    Attribution 3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture
    library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.585, 1.75, 0.268]
  rotation: null
  mesh_extent: [60.1718, 179.8756, 27.5678]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 18153
  parts:
    EyeIris: {role: fixed, kind: cloth, color: [0.0741, 0.0827, 0.1367], texture: true}
    EyePupil: {role: fixed, kind: cloth, color: [0.0, 0.0, 0.0], texture: true}
    EyeWhite: {role: fixed, kind: cloth, color: [0.725, 0.6916, 0.6784], texture: true}
    Eyelash: {role: fixed, kind: cloth, color: [0.0011, 0.0006, 0.0], texture: true}
    FaceSkin: {role: fixed, kind: cloth, color: [0.4113, 0.1051, 0.0431], texture: true}
    FootNails: {role: fixed, kind: skin, color: [0.3006, 0.0572, 0.0278], texture: false}
    FootSkin: {role: fixed, kind: skin, color: [0.5726, 0.301, 0.1938], texture: false}
    HairDark: {role: fixed, kind: cloth, color: [0.0076, 0.0009, 0.0001], texture: true}
    HandNails: {role: fixed, kind: skin, color: [0.3895, 0.0793, 0.0335], texture: false}
    Hands: {role: fixed, kind: skin, color: [0.5726, 0.301, 0.1938], texture: false}
    HandsWrists: {role: fixed, kind: skin, color: [0.5726, 0.301, 0.1938], texture: false}
    LegsSkin: {role: fixed, kind: skin, color: [0.5726, 0.301, 0.1938], texture: false}
    Lips: {role: fixed, kind: cloth, color: [0.2221, 0.002, 0.0015], texture: true}
    NeckSkin: {role: fixed, kind: cloth, color: [0.4113, 0.1051, 0.0431], texture: true}
    Pants: {role: fixed, kind: cloth, color: [0.5493, 0.2548, 0.0594], texture: false}
    PantsButton: {role: fixed, kind: cloth, color: [0.064, 0.0274, 0.0], texture: false}
    PantsShorts: {role: fixed, kind: cloth, color: [0.5493, 0.2548, 0.0594], texture: false}
    Shirt: {role: fixed, kind: cloth, color: [0.7037, 0.7037, 0.7037], texture: false}
    ShirtBottom: {role: fixed, kind: cloth, color: [0.7037, 0.7037, 0.7037], texture: false}
    ShirtSleeve: {role: fixed, kind: cloth, color: [0.7037, 0.7037, 0.7037], texture: false}
    ShoeInsole: {role: fixed, kind: rubber, color: [0.7561, 0.6431, 0.3859], texture: false}
    ShoeSole: {role: fixed, kind: rubber, color: [0.5277, 0.3825, 0.1994], texture: false}
    ShoeStrap: {role: fixed, kind: rubber, color: [0.3294, 0.1914, 0.0125], texture: false}
- id: sh3d/blendswap-cc-by/bike
  name: Bike
  class: bicycle
  kind: city
  archive: BlendSwap-CC-BY.sh3f
  model: blendswap-cc-by/bike/bike.obj
  catalog_id: Blend Swap CC-BY#bike
  creator: Rodrigoalves123
  licence: CC-BY-3.0
  attribution: '"Bike" by Rodrigoalves123 (Blend Swap; converted by Emmanuel Puybaret / eTeks), Creative
    Commons Attribution 3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s
    furniture library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.407, 0.765, 1.163]
  rotation: null
  mesh_extent: [40.72766, 76.48148, 116.31854]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 15120
  parts:
    Material: {role: frame, kind: paint, color: [0.91, 0.91, 0.91], texture: false}
    Material.001: {role: fixed, kind: plastic, color: [0.3, 0.6, 0.8], texture: false}
    Material.002: {role: fixed, kind: plastic, color: [0.31, 0.31, 0.31], texture: false}
    Material.003: {role: fixed, kind: matte, color: [0.19, 0.19, 0.19], texture: false}
- id: sh3d/scopia/bicycle
  name: Bicycle
  class: bicycle
  kind: city
  archive: Scopia.sh3f
  model: scopia/bicycle/bicycle.obj
  catalog_id: Scopia#bicycle
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Bicycle" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.46, 0.843, 1.492]
  rotation: null
  mesh_extent: [45.96725, 84.3316, 149.19069]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 3976
  parts:
    chrome: {role: metal, kind: metal, color: [0.64, 0.64, 0.64], texture: false}
    firstcolor: {role: frame, kind: paint, color: [0.0534, 0.0534, 0.0534], texture: false}
    mudguards: {role: fixed, kind: plastic, color: [0.0534, 0.0534, 0.0534], texture: false}
    plastic: {role: fixed, kind: matte, color: [0.0486, 0.0486, 0.0486], texture: false}
    rubber: {role: tyre, kind: rubber, color: [0.0265, 0.0265, 0.0265], texture: false}
    seat: {role: saddle, kind: plastic, color: [0.0299, 0.0299, 0.0299], texture: false}
    textured: {role: fixed, kind: matte, color: [0.0284, 0.0284, 0.0284], texture: true}
    tires: {role: tyre, kind: rubber, color: [0.0117, 0.0117, 0.0117], texture: false}
- id: sh3d/scopia/truck
  name: Truck
  class: truck
  kind: box_truck
  archive: Scopia.sh3f
  model: scopia/truck/truck.obj
  catalog_id: Scopia#truck
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Truck" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.718, 3.4, 6.3]
  rotation: null
  mesh_extent: [271.8063, 339.95903, 630.03659]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 10380
  parts:
    black-metal: {role: fixed, kind: metal, color: [0.0163, 0.0163, 0.0163], texture: false}
    black-plastic: {role: fixed, kind: plastic, color: [0.0835, 0.0835, 0.0835], texture: false}
    glass: {role: fixed, kind: glass, color: [0.2214, 0.2621, 0.3506], texture: false}
    grey-metal: {role: fixed, kind: metal, color: [0.0919, 0.0919, 0.0919], texture: false}
    grey-metal-wheels: {role: fixed, kind: metal, color: [0.2656, 0.2635, 0.2632], texture: true}
    grey-metalic-frame: {role: fixed, kind: metal, color: [0.336, 0.336, 0.336], texture: false}
    orange-lights: {role: fixed, kind: matte, color: [0.8, 0.2351, 0.0326], texture: false}
    red-cabin: {role: fixed, kind: plastic, color: [0.4741, 0.0267, 0.0267], texture: false}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [0.8, 0.8, 0.8], texture: false}
    textured: {role: fixed, kind: matte, color: [0.3098, 0.3073, 0.307], texture: true}
    white-container: {role: fixed, kind: matte, color: [0.64, 0.64, 0.64], texture: false}
- id: sh3d/blendswap-cc-by/dafTruck
  name: Truck
  class: truck
  kind: semi
  archive: BlendSwap-CC-BY.sh3f
  model: blendswap-cc-by/dafTruck/dafTruck.obj
  catalog_id: Blend Swap CC-BY#dafTruck
  creator: Kartoffelphantom
  licence: CC-BY-3.0
  attribution: '"Truck" by Kartoffelphantom (Blend Swap; converted by Emmanuel Puybaret / eTeks), Creative
    Commons Attribution 3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s
    furniture library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [3.058, 4.005, 16.536]
  rotation: null
  mesh_extent: [305.81958, 400.48265, 1653.54803]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 5516
  parts:
    Cabin: {role: fixed, kind: matte, color: [0.3446, 0.3349, 0.3265], texture: true}
    Glass: {role: fixed, kind: glass, color: [0.3446, 0.3349, 0.3265], texture: true}
    Payload: {role: fixed, kind: matte, color: [0.3446, 0.3349, 0.3265], texture: true}
    Trailer: {role: fixed, kind: matte, color: [0.3446, 0.3349, 0.3265], texture: true}
    Truck: {role: fixed, kind: matte, color: [0.3446, 0.3349, 0.3265], texture: true}
- id: sh3d/scopia/bus
  name: Bus
  class: bus
  kind: coach
  archive: Scopia.sh3f
  model: scopia/bus/bus.obj
  catalog_id: Scopia#bus
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Bus" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.795, 3.667, 14.043]
  rotation: null
  mesh_extent: [279.5329, 366.68597, 1404.3385]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 4206
  parts:
    blackplastics: {role: fixed, kind: matte, color: [0.0128, 0.0128, 0.0128], texture: false}
    firstcolor: {role: fixed, kind: plastic, color: [0.7177, 0.7177, 0.7177], texture: false}
    glass: {role: fixed, kind: glass, color: [0.1615, 0.1615, 0.1615], texture: false}
    interior: {role: fixed, kind: matte, color: [0.0151, 0.0151, 0.0151], texture: false}
    lines: {role: fixed, kind: plastic, color: [0.0668, 0.0668, 0.0668], texture: false}
    lowparts: {role: fixed, kind: matte, color: [0.0098, 0.0098, 0.0098], texture: false}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [0.8, 0.8, 0.8], texture: false}
    textured: {role: fixed, kind: matte, color: [0.0863, 0.076, 0.0823], texture: true}
    tires: {role: fixed, kind: matte, color: [0.0039, 0.0039, 0.0039], texture: false}
- id: sh3d/scopia/cityBus
  name: City bus
  class: bus
  kind: city
  archive: Scopia.sh3f
  model: scopia/cityBus/cityBus.obj
  catalog_id: Scopia#cityBus
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"City bus" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [3.031, 3.02, 12.192]
  rotation: null
  mesh_extent: [303.081, 301.98499, 1219.17627]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 11104
  parts:
    accentColor: {role: fixed, kind: matte, color: [0.0168, 0.41, 0.4798], texture: false}
    blackInterior: {role: fixed, kind: matte, color: [0.05, 0.05, 0.05], texture: false}
    blackPlastic: {role: fixed, kind: matte, color: [0.08, 0.08, 0.08], texture: false}
    blackPlasticRearviews: {role: fixed, kind: matte, color: [0.0066, 0.0066, 0.0066], texture: false}
    blackRubber: {role: fixed, kind: matte, color: [0.08, 0.08, 0.08], texture: false}
    bumper: {role: fixed, kind: matte, color: [0.2019, 0.2019, 0.2019], texture: false}
    darkColor: {role: fixed, kind: matte, color: [0.0493, 0.0493, 0.0493], texture: false}
    darkglass: {role: fixed, kind: glass, color: [0.0248, 0.0248, 0.0248], texture: false}
    display: {role: fixed, kind: matte, color: [0.0095, 0.0095, 0.0095], texture: false}
    glass: {role: fixed, kind: glass, color: [0.1937, 0.2234, 0.2423], texture: false}
    mirror: {role: fixed, kind: chrome, color: [0.8, 0.8, 0.8], texture: false}
    texturedParts: {role: fixed, kind: matte, color: [0.1047, 0.0717, 0.0618], texture: true}
    tires: {role: fixed, kind: matte, color: [0.02, 0.02, 0.02], texture: false}
    whiteBase: {role: fixed, kind: matte, color: [0.8602, 0.8602, 0.8602], texture: false}
- id: sh3d/scopia/yamaha-yzr-r6
  name: Yamaha YZR R6
  class: motorbike
  kind: sport
  archive: Scopia.sh3f
  model: scopia/yamaha-yzr-r6/yamaha-yzr-r6.obj
  catalog_id: Scopia#yamaha-yzr-r6
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Yamaha YZR R6" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons
    Attribution 3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture
    library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.796, 1.148, 2.031]
  rotation: null
  mesh_extent: [79.55096, 114.76888, 203.12877]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 4360
  parts:
    black-leather: {role: fixed, kind: matte, color: [0.017, 0.0067, 0.0066], texture: true}
    black-metal: {role: fixed, kind: metal, color: [0.0096, 0.0038, 0.0037], texture: true}
    black-metal-textured: {role: fixed, kind: metal, color: [0.0096, 0.0038, 0.0037], texture: true}
    black-metal_NONE: {role: fixed, kind: metal, color: [0.0376, 0.0376, 0.0376], texture: false}
    black-plastic: {role: fixed, kind: matte, color: [0.0356, 0.0356, 0.0356], texture: false}
    front-lights: {role: fixed, kind: plastic, color: [0.2546, 0.1001, 0.0991], texture: true}
    glass: {role: fixed, kind: glass, color: [0.4636, 0.5277, 0.64], texture: false}
    gold-metal: {role: fixed, kind: metal, color: [0.4057, 0.373, 0.211], texture: false}
    grey-metal: {role: fixed, kind: metal, color: [0.1033, 0.0406, 0.0402], texture: true}
    lights: {role: fixed, kind: matte, color: [0.2037, 0.0, 0.0], texture: true}
    metal: {role: fixed, kind: metal, color: [0.3434, 0.3434, 0.3434], texture: false}
    red-color-front: {role: fixed, kind: matte, color: [0.8, 0.0056, 0.0], texture: false}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [1.0, 1.0, 1.0], texture: false}
    tap: {role: fixed, kind: matte, color: [0.2037, 0.0006, 0.0], texture: true}
    tires: {role: fixed, kind: matte, color: [0.0185, 0.0073, 0.0072], texture: true}
    white-watch: {role: fixed, kind: matte, color: [0.2546, 0.1001, 0.0991], texture: true}
    yellow-plastic: {role: fixed, kind: plastic, color: [1.0, 0.9617, 0.7793], texture: false}
- id: sh3d/scopia/scooter2
  name: Scooter
  class: motorbike
  kind: scooter
  archive: Scopia.sh3f
  model: scopia/scooter2/scooter2.obj
  catalog_id: Scopia#scooter2
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Scooter" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.764, 1.208, 1.731]
  rotation: null
  mesh_extent: [76.36257, 120.83313, 173.07857]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 2413
  parts:
    backprotection: {role: fixed, kind: plastic, color: [0.7063, 0.7063, 0.7063], texture: false}
    blackpaintedmetal: {role: fixed, kind: metal, color: [0.0098, 0.0098, 0.0098], texture: false}
    blackplastics: {role: fixed, kind: matte, color: [0.0107, 0.0107, 0.0107], texture: false}
    blackseat: {role: fixed, kind: matte, color: [0.0203, 0.0203, 0.0203], texture: false}
    chrome: {role: fixed, kind: metal, color: [0.4831, 0.4831, 0.4831], texture: false}
    firstcolor: {role: fixed, kind: matte, color: [0.1176, 0.1107, 0.4366], texture: false}
    greydarkplastics: {role: fixed, kind: matte, color: [0.044, 0.044, 0.044], texture: false}
    greymattedmetal: {role: fixed, kind: metal, color: [0.3075, 0.3075, 0.3075], texture: false}
    secondcolor: {role: fixed, kind: matte, color: [0.684, 0.684, 0.684], texture: false}
    sweethome3d_window_mirror: {role: fixed, kind: chrome, color: [0.8, 0.8, 0.8], texture: false}
    textured: {role: fixed, kind: matte, color: [0.2293, 0.2072, 0.2057], texture: true}
    tires: {role: fixed, kind: matte, color: [0.0039, 0.0039, 0.0039], texture: false}
- id: sh3d/scopia/cypress
  name: Cypress
  class: tree
  kind: cypress
  archive: Scopia.sh3f
  model: scopia/cypress/cypress.obj
  catalog_id: Scopia#cypress
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Cypress" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.322, 5.6, 1.342]
  rotation: null
  mesh_extent: [132.17001, 559.96001, 134.17]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 25344
  parts:
    Leaves: {role: fixed, kind: matte, color: [0.0749, 0.1012, 0.0647], texture: true}
    Trunk: {role: fixed, kind: matte, color: [0.1643, 0.1427, 0.1141], texture: true}
- id: sh3d/scopia/bamboo
  name: Bamboo
  class: tree
  kind: bamboo
  archive: Scopia.sh3f
  model: scopia/bamboo/bamboo.obj
  catalog_id: Scopia#bamboo
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Bamboo" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.995, 5.0, 2.777]
  rotation: null
  mesh_extent: [299.55, 500.02001, 277.7]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 56684
  parts:
    Leaves: {role: fixed, kind: matte, color: [0.155, 0.1881, 0.0487], texture: true}
    Trunk: {role: fixed, kind: matte, color: [0.155, 0.1881, 0.0487], texture: true}
- id: sh3d/scopia/pine
  name: Pine
  class: tree
  kind: pine
  archive: Scopia.sh3f
  model: scopia/pine/pine.obj
  catalog_id: Scopia#pine
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Pine" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [3.745, 5.457, 3.789]
  rotation: null
  mesh_extent: [374.53, 545.67999, 378.91]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 108810
  parts:
    Leaves: {role: fixed, kind: matte, color: [0.3036, 0.2839, 0.2539], texture: true}
    Trunk: {role: fixed, kind: matte, color: [0.3036, 0.2839, 0.2539], texture: true}
- id: sh3d/scopia/poplar
  name: Poplar
  class: tree
  kind: poplar
  archive: Scopia.sh3f
  model: scopia/poplar/poplar.obj
  catalog_id: Scopia#poplar
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Poplar" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [4.044, 7.3, 3.754]
  rotation: null
  mesh_extent: [404.41, 730.03003, 375.44]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 132050
  parts:
    Leaves: {role: fixed, kind: matte, color: [0.0287, 0.1355, 0.0091], texture: true}
    Trunk: {role: fixed, kind: matte, color: [0.0188, 0.0223, 0.0092], texture: true}
- id: sh3d/scopia/bush
  name: Bush
  class: hedge
  kind: bush
  archive: Scopia.sh3f
  model: scopia/bush/bush.obj
  catalog_id: Scopia#bush
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Bush" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.516, 1.312, 1.435]
  rotation: null
  mesh_extent: [151.6, 131.19, 143.47]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 40292
  parts:
    leaves: {role: fixed, kind: matte, color: [0.0069, 0.0374, 0.0008], texture: true}
    trunk: {role: fixed, kind: matte, color: [0.0402, 0.021, 0.0041], texture: true}
- id: sh3d/scopia/hedge
  name: Hedge
  class: hedge
  kind: hedge
  archive: Scopia.sh3f
  model: scopia/hedge/hedge.obj
  catalog_id: Scopia#hedge
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Hedge" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.509, 1.063, 1.046]
  rotation: null
  mesh_extent: [150.89, 106.28, 104.64]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 16991
  parts:
    branches: {role: fixed, kind: matte, color: [0.0155, 0.0071, 0.0021], texture: true}
    leaves: {role: fixed, kind: matte, color: [0.0566, 0.1126, 0.0036], texture: true}
- id: sh3d/scopia/high-hedge
  name: High hedge
  class: hedge
  kind: high_hedge
  archive: Scopia.sh3f
  model: scopia/high-hedge/high-hedge.obj
  catalog_id: Scopia#high-hedge
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"High hedge" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.507, 1.79, 1.041]
  rotation: null
  mesh_extent: [150.71, 179.0, 104.15]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 30773
  parts:
    branches: {role: fixed, kind: matte, color: [0.0155, 0.0071, 0.0021], texture: true}
    leaves: {role: fixed, kind: matte, color: [0.0566, 0.1126, 0.0036], texture: true}
- id: sh3d/katorlegaz/concrete-bench
  name: Concrete bench
  class: bench
  kind: concrete
  archive: KatorLegaz.sh3f
  model: katorlegaz/concrete-bench/concrete-bench.obj
  catalog_id: Kator Legaz#concrete-bench
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Concrete bench" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0 United
    States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.423, 0.729, 0.6]
  rotation: null
  mesh_extent: [14.22119, 7.28627, 5.99777]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 6020
  parts:
    Concrete: {role: fixed, kind: plastic, color: [0.6955, 0.6875, 0.7115], texture: false}
    Wood_slats: {role: fixed, kind: matte, color: [0.5701, 0.4721, 0.2705], texture: false}
- id: sh3d/katorlegaz/painted-bench
  name: Painted bench
  class: bench
  kind: painted
  archive: KatorLegaz.sh3f
  model: katorlegaz/painted-bench/painted-bench.obj
  catalog_id: Kator Legaz#painted-bench
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Painted bench" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0 United
    States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [1.426, 0.8, 0.518]
  rotation: null
  mesh_extent: [12.0, 6.7341, 4.36248]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 360
  parts:
    White_paint: {role: fixed, kind: plastic, color: [0.8, 0.8, 0.8], texture: false}
- id: sh3d/blendswap-cc-0/bench
  name: Bench
  class: bench
  kind: park
  archive: BlendSwap-CC-0.sh3f
  model: blendswap-cc-0/bench/bench.obj
  catalog_id: Blend Swap CC-0#bench
  creator: Ulanbek
  licence: CC0-1.0
  attribution: '"Bench" by Ulanbek (Blend Swap; converted by Emmanuel Puybaret / eTeks), Creative Commons
    Zero 1.0 (public domain dedication) (https://creativecommons.org/publicdomain/zero/1.0/), from Sweet
    Home 3D''s furniture library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured
    by rawsight'
  size_m: [1.701, 0.508, 0.459]
  rotation: null
  mesh_extent: [170.16271, 50.84362, 45.9859]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 2516
  parts:
    darkGrey: {role: fixed, kind: matte, color: [0.3, 0.3, 0.3], texture: false}
    green: {role: fixed, kind: matte, color: [0.25, 0.5, 0.18], texture: false}
    wood2: {role: fixed, kind: matte, color: [0.4396, 0.3041, 0.182], texture: true}
- id: sh3d/scopia/wood_bank
  name: Wood bank
  class: bench
  kind: wood
  archive: Scopia.sh3f
  model: scopia/wood_bank/wood_bank.obj
  catalog_id: Scopia#wood_bank
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Wood bank" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [2.0, 0.985, 1.003]
  rotation: null
  mesh_extent: [1.99766, 0.98427, 1.00217]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 8592
  parts:
    hierro_banco: {role: fixed, kind: metal, color: [0.1868, 0.1868, 0.1868], texture: false}
    wood: {role: fixed, kind: plastic, color: [0.5224, 0.2848, 0.0443], texture: true}
- id: sh3d/katorlegaz/park-trashcan
  name: Park trashcan
  class: bin
  kind: park
  archive: KatorLegaz.sh3f
  model: katorlegaz/park-trashcan/park-trashcan.obj
  catalog_id: Kator Legaz#park-trashcan
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Park trashcan" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0 United
    States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.79, 0.858, 0.79]
  rotation: null
  mesh_extent: [7.90001, 8.58282, 7.90001]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 7332
  parts:
    Aluminum: {role: fixed, kind: metal, color: [0.56, 0.56, 0.56], texture: false}
    Green_paint: {role: fixed, kind: plastic, color: [0.0, 0.4, 0.0], texture: false}
    Green_plastic: {role: fixed, kind: plastic, color: [0.0, 0.48, 0.0], texture: false}
- id: sh3d/katorlegaz/residential-trashcan
  name: Residential trashcan
  class: bin
  kind: wheelie
  archive: KatorLegaz.sh3f
  model: katorlegaz/residential-trashcan/residential-trashcan.obj
  catalog_id: Kator Legaz#residential-trashcan
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Residential trashcan" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution
    3.0 United States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture
    library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.586, 0.8, 0.586]
  rotation: null
  mesh_extent: [4.37089, 5.96399, 4.37088]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 23696
  parts:
    METAL_aluminum: {role: fixed, kind: metal, color: [0.56, 0.56, 0.56], texture: false}
    PLASTIC_black: {role: fixed, kind: plastic, color: [0.2, 0.2, 0.2], texture: false}
    PLASTIC_green: {role: fixed, kind: plastic, color: [0.2893, 0.4799, 0.3661], texture: false}
- id: sh3d/katorlegaz/fire-hydrant
  name: Fire hydrant
  class: hydrant
  kind: hydrant
  archive: KatorLegaz.sh3f
  model: katorlegaz/fire-hydrant/fire-hydrant.obj
  catalog_id: Kator Legaz#fire-hydrant
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Fire hydrant" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0 United
    States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.414, 0.764, 0.333]
  rotation: null
  mesh_extent: [41.42266, 76.42385, 33.30966]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 31040
  parts:
    PAINT_shiny_red: {role: fixed, kind: plastic, color: [0.8, 0.0, 0.0], texture: false}
- id: sh3d/katorlegaz/classic-lamppost
  name: Classic lamppost
  class: street_lamp
  kind: classic
  archive: KatorLegaz.sh3f
  model: katorlegaz/classic-lamppost/classic-lamppost.obj
  catalog_id: Kator Legaz#classic-lamppost
  creator: Kator Legaz
  licence: CC-BY-3.0-US
  attribution: '"Classic lamppost" by Andrew Kator & Jennifer Legaz, Creative Commons Attribution 3.0
    United States (https://creativecommons.org/licenses/by/3.0/us/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.3, 2.5, 0.3]
  rotation: null
  mesh_extent: [2.4, 20.00666, 2.4]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 588
  parts:
    Black_paint: {role: fixed, kind: plastic, color: [0.08, 0.08, 0.08], texture: false}
    Glass: {role: fixed, kind: glass, color: [0.48, 0.48, 0.56], texture: false}
    concrete: {role: fixed, kind: plastic, color: [0.6955, 0.6875, 0.7115], texture: false}
    stainless_steel: {role: fixed, kind: metal, color: [0.64, 0.64, 0.64], texture: false}
- id: sh3d/scopia/farola1
  name: Street lamp
  class: street_lamp
  kind: lantern
  archive: Scopia.sh3f
  model: scopia/farola1/farola1.obj
  catalog_id: Scopia#farola1
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Street lamp" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.439, 2.5, 0.435]
  rotation: null
  mesh_extent: [0.66306, 3.77928, 0.6583]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 11952
  parts:
    cristal_blanco: {role: fixed, kind: glass, color: [0.64, 0.64, 0.64], texture: false}
    luz_lamp: {role: fixed, kind: matte, color: [0.64, 0.64, 0.64], texture: false}
    metalInto: {role: fixed, kind: metal, color: [0.0848, 0.0848, 0.0848], texture: false}
    metal_lamp: {role: fixed, kind: metal, color: [0.1182, 0.1182, 0.1182], texture: false}
    negrobombi: {role: fixed, kind: plastic, color: [0.1116, 0.1116, 0.1116], texture: false}
    plasticblanc: {role: fixed, kind: plastic, color: [0.5775, 0.5788, 0.5501], texture: false}
    plasticblanc2: {role: fixed, kind: matte, color: [0.8, 0.8, 0.8], texture: false}
    plasticnegret: {role: fixed, kind: plastic, color: [0.1351, 0.1354, 0.1297], texture: false}
- id: sh3d/scopia/candelabre
  name: Street light
  class: street_lamp
  kind: arm
  archive: Scopia.sh3f
  model: scopia/candelabre/candelabre.obj
  catalog_id: Scopia#candelabre
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Street light" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.43, 7.382, 1.452]
  rotation: null
  mesh_extent: [42.98338, 738.16541, 145.19101]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 871
  parts:
    chrome: {role: fixed, kind: metal, color: [0.3508, 0.3508, 0.3508], texture: false}
    glass: {role: fixed, kind: glass, color: [0.2366, 0.2366, 0.2366], texture: false}
    iron: {role: fixed, kind: metal, color: [0.1476, 0.1085, 0.0818], texture: false}
- id: sh3d/blendswap-cc-0/mofx_mailbox
  name: Mailbox
  class: mailbox
  kind: post
  archive: BlendSwap-CC-0.sh3f
  model: blendswap-cc-0/mofx_mailbox/mofx_mailbox.obj
  catalog_id: Blend Swap CC-0#mofx_mailbox
  creator: Mofx
  licence: CC0-1.0
  attribution: '"Mailbox" by Mofx (Blend Swap; converted by Emmanuel Puybaret / eTeks), Creative Commons
    Zero 1.0 (public domain dedication) (https://creativecommons.org/publicdomain/zero/1.0/), from Sweet
    Home 3D''s furniture library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured
    by rawsight'
  size_m: [0.159, 0.8155, 0.465]
  rotation: null
  mesh_extent: [15.89834, 81.55, 46.48259]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 4621
  parts:
    Flag: {role: fixed, kind: plastic, color: [0.64, 0.0, 0.0213], texture: false}
    Metal: {role: fixed, kind: metal, color: [0.0233, 0.0233, 0.0233], texture: false}
    Wood: {role: fixed, kind: plastic, color: [0.4469, 0.3305, 0.1697], texture: true}
- id: sh3d/scopia/letters_box
  name: Letters box
  class: mailbox
  kind: wall
  archive: Scopia.sh3f
  model: scopia/letters_box/letters_box.obj
  catalog_id: Scopia#letters_box
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Letters box" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.31, 0.405, 0.122]
  rotation: null
  mesh_extent: [31.0, 40.54856, 12.20685]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 622
  parts:
    green-metal: {role: fixed, kind: metal, color: [0.147, 0.2086, 0.162], texture: false}
    green-metal-textured: {role: fixed, kind: metal, color: [0.147, 0.2086, 0.162], texture: true}
    metal: {role: fixed, kind: metal, color: [0.5488, 0.5488, 0.5488], texture: false}
- id: sh3d/blendswap-cc-0/pedestrianRailing1
  name: Pedestrian railing
  class: railing
  kind: railing
  archive: BlendSwap-CC-0.sh3f
  model: blendswap-cc-0/pedestrianRailing1/pedestrianRailing1.obj
  catalog_id: Blend Swap CC-0#pedestrianRailing1
  creator: Colkaih
  licence: CC0-1.0
  attribution: '"Pedestrian railing" by Colkaih (Blend Swap; converted by Emmanuel Puybaret / eTeks),
    Creative Commons Zero 1.0 (public domain dedication) (https://creativecommons.org/publicdomain/zero/1.0/),
    from Sweet Home 3D''s furniture library (Debian package sweethome3d-furniture 1.8-1); rescaled and
    recoloured by rawsight'
  size_m: [2.081, 1.039, 0.048]
  rotation: null
  mesh_extent: [208.10999, 103.92, 4.78]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 11108
  parts:
    PedestrianRailing: {role: fixed, kind: matte, color: [0.5, 0.5, 0.5], texture: false}
- id: sh3d/blendswap-cc-0/pedestrianRailing2
  name: Pedestrian railing
  class: railing
  kind: railing
  archive: BlendSwap-CC-0.sh3f
  model: blendswap-cc-0/pedestrianRailing2/pedestrianRailing2.obj
  catalog_id: Blend Swap CC-0#pedestrianRailing2
  creator: Colkaih
  licence: CC0-1.0
  attribution: '"Pedestrian railing" by Colkaih (Blend Swap; converted by Emmanuel Puybaret / eTeks),
    Creative Commons Zero 1.0 (public domain dedication) (https://creativecommons.org/publicdomain/zero/1.0/),
    from Sweet Home 3D''s furniture library (Debian package sweethome3d-furniture 1.8-1); rescaled and
    recoloured by rawsight'
  size_m: [2.0, 1.089, 0.05]
  rotation: null
  mesh_extent: [200.0, 108.87, 5.0]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 8083
  parts:
    PedestrianRailing: {role: fixed, kind: matte, color: [0.5, 0.5, 0.5], texture: false}
- id: sh3d/blendswap-cc-0/fence
  name: Fence
  class: fence
  kind: victorian
  archive: BlendSwap-CC-0.sh3f
  model: blendswap-cc-0/fence/fence.obj
  catalog_id: Blend Swap CC-0#fence
  creator: Dobbs
  licence: CC0-1.0
  attribution: '"Fence" by Dobbs (Blend Swap; converted by Emmanuel Puybaret / eTeks), Creative Commons
    Zero 1.0 (public domain dedication) (https://creativecommons.org/publicdomain/zero/1.0/), from Sweet
    Home 3D''s furniture library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured
    by rawsight'
  size_m: [1.796, 1.049, 0.0584]
  rotation: null
  mesh_extent: [179.64, 104.865, 5.845]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 19368
  parts:
    Feet: {role: fixed, kind: matte, color: [0.19, 0.19, 0.19], texture: false}
    Material: {role: fixed, kind: matte, color: [0.19, 0.19, 0.19], texture: false}
- id: sh3d/blendswap-cc-0/plantie
  name: Plant box
  class: planter
  kind: box
  archive: BlendSwap-CC-0.sh3f
  model: blendswap-cc-0/plantie/plantie.obj
  catalog_id: Blend Swap CC-0#plantie
  creator: Rendars
  licence: CC0-1.0
  attribution: '"Plant box" by Rendars (Blend Swap; converted by Emmanuel Puybaret / eTeks), Creative
    Commons Zero 1.0 (public domain dedication) (https://creativecommons.org/publicdomain/zero/1.0/),
    from Sweet Home 3D''s furniture library (Debian package sweethome3d-furniture 1.8-1); rescaled and
    recoloured by rawsight'
  size_m: [0.689, 0.373, 0.277]
  rotation: null
  mesh_extent: [68.89, 37.31, 27.7]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 22838
  parts:
    Box: {role: fixed, kind: matte, color: [0.8, 0.8, 0.8], texture: false}
    Ground: {role: fixed, kind: matte, color: [0.3224, 0.1682, 0.0762], texture: true}
    Leaf: {role: fixed, kind: matte, color: [0.3875, 0.4431, 0.3486], texture: true}
- id: sh3d/blendswap-cc-0/rock1
  name: Rock
  class: rock
  kind: rock
  archive: BlendSwap-CC-0.sh3f
  model: blendswap-cc-0/rock1/rock1.obj
  catalog_id: Blend Swap CC-0#rock1
  creator: 10000bones
  licence: CC0-1.0
  attribution: '"Rock" by 10000bones (Blend Swap; converted by Emmanuel Puybaret / eTeks), Creative Commons
    Zero 1.0 (public domain dedication) (https://creativecommons.org/publicdomain/zero/1.0/), from Sweet
    Home 3D''s furniture library (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured
    by rawsight'
  size_m: [0.505, 0.5, 0.337]
  rotation: null
  mesh_extent: [50.5, 50.03, 33.74]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 332
  parts:
    Rock: {role: fixed, kind: matte, color: [0.3069, 0.2819, 0.2158], texture: true}
- id: sh3d/scopia/cone
  name: Cone
  class: cone
  kind: traffic_cone
  archive: Scopia.sh3f
  model: scopia/cone/cone.obj
  catalog_id: Scopia#cone
  creator: Scopia
  licence: CC-BY-3.0
  attribution: '"Cone" by Scopia Visual Interfaces Systems (www.scopia.es), Creative Commons Attribution
    3.0 Unported (https://creativecommons.org/licenses/by/3.0/), from Sweet Home 3D''s furniture library
    (Debian package sweethome3d-furniture 1.8-1); rescaled and recoloured by rawsight'
  size_m: [0.379, 0.7, 0.379]
  rotation: null
  mesh_extent: [37.93813, 70.0, 37.93813]
  up_axis: +y
  front_axis: +z
  ground: lowest_vertex
  faces: 704
  parts:
    redplastic: {role: fixed, kind: plastic, color: [0.7237, 0.0083, 0.0], texture: false}
    whiteplastic: {role: fixed, kind: plastic, color: [0.662, 0.662, 0.662], texture: false}
