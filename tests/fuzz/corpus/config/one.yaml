duration: 300
