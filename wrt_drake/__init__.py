"""wrt-drake: task-driven tactile exploration for a Barrett WAM + BarrettHand on Drake."""
