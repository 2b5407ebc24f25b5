-- match_param: one row per match; the server parameters the views need, from the match's own server_param line
-- (the defaults, for matches without a game record, are rcssserver's).
with

log as (select * from {{ ref('log') }}),

final as (
    select
        log_id,
        coalesce(
            try_cast(json_extract_string(server_param, '$.ball_decay') as double), {{ domain.goals.default_ball_decay }}
        ) as ball_decay,
        coalesce(
            try_cast(json_extract_string(server_param, '$.goal_width') as double), {{ domain.goals.default_goal_width }}
        ) as goal_width,
        coalesce(try_cast(json_extract_string(server_param, '$.ball_size') as double), 0.085) as ball_size,
    from log
)

select * from final
