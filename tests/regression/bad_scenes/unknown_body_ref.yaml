bodies: [{name: capsule, model: lsm_shell}]
adhesion: [{model: bell, between: [capsule, floor]}]
