<?xml version="1.0"?>
<!-- Thruster of the placeholder motor: thrust is whatever the engine hands it (zero here).
     The YAK-54's thrust is the external force "propeller" in yak54.xml; see README.md. -->
<direct name="direct"/>
