"""The operator's side of the ground floor: the frames a skeleton is given in and the change of
axes between them (`skeleton.axes`), the small vector helpers every retargeting kit shares
(`skeleton.vectors`) and the bones of the operator's stick figure (`skeleton.bones`). It imports
nothing of the project: the ROS-PC's retargeting, the tools that draw the operator and the ROS 2
wire layer all read it.
"""
