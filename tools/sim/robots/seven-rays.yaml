# Seven rays over the same 30 degree cone (the model casts 5): the cone
# sampled finer, so oblique walls and posts near its edge weigh differently.
name: seven-rays
ir: {rays: 7}
