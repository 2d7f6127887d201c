<?xml version="1.0"?>
<model name="rabbit">
  <link name="torso"/>
</model>
