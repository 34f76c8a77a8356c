<?xml version="1.0"?>
<!-- Drake/ROS package holding dexter_drake's robot models; resolve its files as
     package://dexter_models/<file> after parser.package_map().AddPackageXml(this file). -->
<package format="2">
  <name>dexter_models</name>
  <version>0.2.0</version>
  <description>SDFormat models of Dexter (UMass LPR bimanual humanoid) for dexter_drake.</description>
  <maintainer email="dexter_drake@example.invalid">dexter_drake maintainers</maintainer>
  <license>BSD-3-Clause</license>
</package>
