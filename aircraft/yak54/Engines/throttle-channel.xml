<?xml version="1.0"?>
<!-- Zero-power electric motor. It exists only so that JSBSim creates the throttle channel
     (fcs/throttle-cmd-norm, fcs/throttle-pos-norm) that FGTrim drives; the thrust of the
     YAK-54 is the external force "propeller" in yak54.xml (see README.md, "Propulsion"). -->
<electric_engine name="throttle-channel">
  <power unit="WATTS"> 0.0 </power>
</electric_engine>
