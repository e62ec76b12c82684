"""Ten ice cubes in a tank are melted by a stream of hot water poured onto
them (the paper's Figure 8): rigid bodies that settle, float up as the tank
fills, jostle and melt where the hot water runs over them, the water
carrying its heat (the paper's Figure 9 draws that temperature).

    meltburn run examples/hot_stream.py --frames 48 --out out/hot_stream
    meltburn preview out/hot_stream

The run writes ``melt.csv`` beside the frames, and each frame's ``.vti``
holds the temperature the ice feels (``temperature``, K).
"""

import meltburn as mb

# A tank 0.6 m square and 0.9 m tall, open at the top, 2 cm cells, in air
# at 0 C.
scene = mb.Scene(
    lower=(0.0, 0.0, 0.0),
    upper=(0.6, 0.9, 0.6),
    resolution=(30, 45, 30),
    walls={"y+": "open"},
    gas=mb.Gas(ambient_temperature=273.0),
)

# Ten cubes of ice (900 kg/m^3) of 8 cm on the floor in two rows, turned a
# little each, dropped from a few centimetres so that they settle, then float
# and jostle as the tank fills.
ice = mb.Rigid(density=900.0, friction=0.3)
melt = mb.Melt(melt_temperature=273.0, coefficient=3e-4)  # 2.4 cm/s in 80 K water
half = 0.04
for n in range(10):
    x, z = 0.08 + 0.11 * (n % 5), 0.24 + 0.13 * (n // 5)
    scene.add_rigid(
        mb.shapes.box((x - half, 0.05, z - half), (x + half, 0.05 + 2 * half, z + half)),
        material=ice,
        angular_velocity=((-1) ** n * 0.8, 0.4, (-1) ** (n // 5) * 0.6),
        melt=melt,
        levels=1,
        name=f"ice{n}",
    )

# A jet of water at 80 C, 8 cm across, pouring down onto the heap at 1.5 m/s.
scene.add_liquid_source(
    mb.shapes.cylinder(center=(0.3, 0.78, 0.3), radius=0.04, height=0.04),
    velocity=(0.0, -1.5, 0.0),
    temperature=353.0,
)
