# Paper Sec. V: observation branch 3x512, action branch 3x512 (ReLU), concatenated, 2x512, scalar.
inputs: null           # the features of env.features the critic reads (null: all)
obs_hidden: [512, 512, 512]
action_hidden: [512, 512, 512]
joint_hidden: [512, 512]
