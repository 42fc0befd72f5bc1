<?xml version="1.0"?>
<package format="2">
  <name>attn_drake</name>
  <version>0.1.0</version>
  <description>Models of the attn-drake workcell: KUKA LWR-IV, parallel gripper, table, basket, objects.</description>
  <maintainer email="dev@attn-drake.invalid">attn-drake developers</maintainer>
  <license>MIT</license>
</package>
