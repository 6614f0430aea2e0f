# A wider IR cone: 60 degrees, twice the rnr-sdk 30 the host's model
# assumes (the hardware sheet's KiKS casts 7 rays over +-60 degrees, so real
# sensors may see wider still). Same 5 rays, now 15 degrees apart.
name: wide-cone
ir: {cone_deg: 60}
