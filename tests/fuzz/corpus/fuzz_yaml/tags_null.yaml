mass: !!float 0.5
stiffness: "300"
damping: ~
