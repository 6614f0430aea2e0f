# Refused: ir.cone is not a key (ir.cone_deg is).
name: bad
ir: {cone: 60}
