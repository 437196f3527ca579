fluid: {nx: 8}
