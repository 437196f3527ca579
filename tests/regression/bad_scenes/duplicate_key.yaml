run: {steps: 10}
run: {steps: 20}
