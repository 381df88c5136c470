capacity: 100000
batch_size: 70         # |B1|
