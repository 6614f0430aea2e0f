ir: {rays: [5
