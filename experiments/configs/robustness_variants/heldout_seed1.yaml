# The default study's full-parameter laws on draws it has never seen (seed 1), model errors only: do its rates
# reproduce within their intervals?
design: model_errors
seed: 1
draws: 40
controllers: [slotine_li_gradient, slotine_li_natural]
