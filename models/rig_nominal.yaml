# Nominal string-rig geometry of the published system (shared/reference/system-facts.md).
# Points in millimetres: base points B_i in the ring frame, helmet points H_i in the helmet
# frame, with the helmet at its nominal pose (axes aligned with the ring's, origins together).
# channel: FPGA encoder channel (0-7) that reads the string.
# length_offset_mm: added to the encoder's homed reading to give the centre-to-centre length.
format: pettwin-rig-geometry
version: 1
name: nominal
strings:
  - {id: 1, channel: 0, base_mm: [121.39, 48.35, 73.67], helmet_mm: [96.99, 66.70, 42.06], length_offset_mm: 0.0}
  - {id: 2, channel: 1, base_mm: [-18.82, 129.30, 73.67], helmet_mm: [9.27, 117.35, 42.06], length_offset_mm: 0.0}
  - {id: 3, channel: 2, base_mm: [-102.56, 80.95, 73.67], helmet_mm: [-106.26, 50.64, 42.06], length_offset_mm: 0.0}
  - {id: 4, channel: 3, base_mm: [-102.56, -80.95, 73.67], helmet_mm: [-106.26, -50.64, 42.06], length_offset_mm: 0.0}
  - {id: 5, channel: 4, base_mm: [-18.82, -129.30, 73.67], helmet_mm: [9.27, -117.35, 42.06], length_offset_mm: 0.0}
  - {id: 6, channel: 5, base_mm: [121.39, -48.35, 73.67], helmet_mm: [96.99, -66.70, 42.06], length_offset_mm: 0.0}
