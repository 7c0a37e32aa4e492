"""The engine's messages in the editor's language.

The engine states every problem and warning as an ``engine.messages.Message``:
an English sentence with a stable ``code`` and the ``params`` that filled it.
The command line prints the English; the editor shows ``text(...)``: the
sentence for the same code in the current language (``app.i18n``), filled with
the same params (a param that is itself a Message is translated too). English
is the engine's own template, so only the other languages are written here.

A test checks that every code the engine uses (project files included) has a
Japanese sentence here, using only the placeholders its English template has.
"""
from __future__ import annotations

from engine.messages import Message, format_text

from . import i18n

# Words MMD users use: モーション (motion), 小節 (bar), 拍 (beat), テンポ (tempo),
# ボーン (a BVH joint), 書き出し (export). BVH keywords (ROOT, JOINT, End Site,
# OFFSET, CHANNELS, MOTION, Frames, Frame Time) stay as they are written in the file.
JA: dict[str, str] = {
    # files in general
    "file.not_found": "ファイルが見つかりません",
    "file.bad_name": "ファイル名として使えません",
    "file.permission": "読み込めません: アクセス権がありません（ファイルのアクセス権を確認してください）",
    "file.unreadable": "読み込めません（{reason}）",
    "file.cannot_read": "読み込めません: {reason}",
    "file.not_regular": "通常のファイルではありません（デバイスやパイプ？）",
    "file.empty": "空のファイルです（0 バイト）",
    "write.no_folder": "書き込めません: フォルダーがありません",
    "write.permission": "書き込めません: アクセス権がありません",
    "write.folder": "書き込めません: フォルダーです",
    "write.other": "書き込めません: {reason}",
    "write.not_a_folder": "ダンサーごとのファイルを書き込めません: フォルダーではなくファイルです",
    # songs
    "audio.bad_channels": "デコードできません: ヘッダーのチャンネル数が {channels} になっています（ファイルが壊れていませんか？）",
    "audio.bad_rate": "使えません: ヘッダーのサンプリングレートが {rate} Hz になっています"
                      "（音声ファイルは {low}〜{high} Hz です。ヘッダーが壊れていませんか？）",
    "audio.wav_fmt_short": "フォーマット情報が途中で切れています",
    "audio.wav_channels": "ヘッダーのチャンネル数が {channels} になっています",
    "audio.wav_rate_zero": "ヘッダーのサンプリングレートが 0 Hz になっています",
    "audio.wav_bits": "ヘッダーの量子化ビット数が {bits} になっています",
    "audio.wav_encoding": "Furitsuke がデコードできない符号化方式です（WAV フォーマットコード 0x{tag:04X}）",
    "audio.wav_damaged": "ヘッダーか音声データが壊れています",
    "audio.wav_no_fmt": "ヘッダーが壊れています（あるはずのフォーマット情報がありません）",
    "audio.bad_wav": "デコードできません: WAV ファイルのようですが、{why}",
    "audio.damaged_kind": "デコードできません: {kind} ファイルのようですが、壊れているか途中で切れています",
    "audio.text": "デコードできません: 音声ではなくテキストが入っています",
    "audio.unknown_format_ffmpeg": "デコードできません: Furitsuke でも ffmpeg でも読めない形式です",
    "audio.unknown_format": "デコードできません: Furitsuke が読める音声形式（WAV、FLAC、Ogg、MP3）ではありません。"
                            "ffmpeg を入れると読める形式が増えます",
    "audio.no_samples": "音声が入っていません（0 サンプル）。途中で切れていませんか？",
    "audio.stopped_of": "壊れています: {total:.1f} 秒のうち {seconds:.1f} 秒でデコードが止まりました。"
                        "書き出し直すかダウンロードし直してください",
    "audio.stopped": "壊れています: {seconds:.1f} 秒でデコードが止まりました。書き出し直すかダウンロードし直してください",
    "audio.too_large_playback": "大きすぎて、このコンピューターのメモリーでは再生用に読み込めません",
    "audio.too_long": "長すぎます（{minutes:.0f} 分）。Furitsuke が解析できる曲は {limit} 分までです。"
                      "踊らせたい部分を切り出してください",
    "audio.too_long_unknown": "長すぎます（{limit} 分を超えています）。Furitsuke が解析できる曲は {limit} 分までです。"
                              "踊らせたい部分を切り出してください",
    "audio.all_nan": "使える音声がありません: すべてのサンプルが NaN か無限大です（浮動小数点のファイルが壊れていませんか？）",
    "audio.folder": "フォルダーです。音声ファイルではありません",
    "audio.not_regular": "通常のファイルではありません（デバイス、パイプ、ソケット）。音声ファイルではありません",
    "song.too_large_memory": "大きすぎて、このコンピューターのメモリーでは解析できません",
    "song.bpm_range": "指定したテンポ {bpm} BPM が 20〜400 の範囲外です",
    "song.downbeat_range": "指定した最初の強拍 {first} 秒が曲の範囲外です（0〜{duration:.2f} 秒）",
    "song.no_audio": "音声が入っていません",
    "song.silent": "無音です（すべてのサンプルが 0）。拍を見つけられません",
    "song.almost_silent": "ほぼ無音です（最大音量がフルスケールより {db:.0f} dB 小さい）。"
                          "拍を見つけられません。ファイルは合っていますか？",
    "song.need_bars_one": "ダンスには 2 小節（8 拍）以上が必要ですが、{seconds:.1f} 秒の中に拍が 1 つしか見つかりませんでした",
    "song.need_bars": "ダンスには 2 小節（8 拍）以上が必要ですが、{seconds:.1f} 秒の中に拍が {beats} 個しか見つかりませんでした",
    "song.too_short": "短すぎます: {need}",
    "song.no_beat": "Furitsuke がたどれる拍がありません（{seconds:.1f} 秒の中に一定のリズムがありません）。"
                    "無音、単調な音、ノイズではありませんか？",
    "song.few_beats": "安定した拍が少なすぎます: {need}",
    # BVH files
    "bvh.field_not_number": "{line} 行目: {what}: {token} は数値ではありません",
    "bvh.field_not_finite": "{line} 行目: {what}: {token} は有限の数値ではありません",
    "bvh.end_site_no_block": "{line} 行目: End Site に '{{' ブロックがありません（{other} 行目に別のものがあります）",
    "bvh.joint_no_block": "{line} 行目: ボーン {name} に '{{' ブロックがありません（{other} 行目に別のものがあります）",
    "bvh.brace_without_joint": "{line} 行目: '{{' の前にボーンがありません",
    "bvh.brace_closes_nothing": "{line} 行目: '}}' が何も閉じていません",
    "bvh.second_root": "{line} 行目: 2 つ目の ROOT があります（1 ファイルに 1 つのスケルトンのみ対応しています）",
    "bvh.joint_outside": "{line} 行目: JOINT が ROOT ブロックの外にあります",
    "bvh.no_name": "{line} 行目: {word} に名前がありません",
    "bvh.too_many_joints": "{line} 行目: ボーンが {limit:,} 個を超えています（実際のスケルトンは多くても数百個です）。"
                           "BVH ファイルですか？",
    "bvh.joint_in_end_site": "{line} 行目: End Site の中に JOINT があります",
    "bvh.end_site_outside": "{line} 行目: End Site がボーンの外にあります",
    "bvh.offset_count": "{line} 行目: OFFSET には数値が 3 つ必要ですが、{count} 個です",
    "bvh.offset_range": "{line} 行目: OFFSET {value:g} が範囲外です（±{limit:g} を超えています）。BVH ファイルですか？",
    "bvh.offset_outside": "{line} 行目: OFFSET がボーンの外にあります",
    "bvh.channels_outside": "{line} 行目: CHANNELS がボーンの外にあります",
    "bvh.channels_no_count": "{line} 行目: CHANNELS に数がありません",
    "bvh.channels_count_not_int": "{line} 行目: CHANNELS の数 {token} が整数ではありません",
    "bvh.channels_count_range": "{line} 行目: CHANNELS の数は 0〜6 ですが、{count} になっています",
    "bvh.channels_mismatch": "{line} 行目: CHANNELS の数は {count} ですが、{listed} 個並んでいます",
    "bvh.unknown_channel": "{line} 行目: 不明なチャンネル {token}（使えるのは Xposition Yposition Zposition "
                           "Xrotation Yrotation Zrotation）",
    "bvh.channel_twice": "{line} 行目: 同じチャンネルが 2 回あります",
    "bvh.motion_unbalanced": "{line} 行目: 階層が閉じる前に MOTION があります（括弧の数が合っていません）",
    "bvh.no_root_before_motion": "{line} 行目: MOTION の前に ROOT ボーンがありません",
    "bvh.unexpected": "{line} 行目: 階層の中に想定外の {token} があります",
    "bvh.no_root": "BVH ファイルではありません（HIERARCHY/ROOT がありません）",
    "bvh.no_motion": "MOTION セクションがありません（ファイルが途中で切れていませんか？）",
    "bvh.data_not_number_end": "{line} 行目: {token} は数値ではありません（その途中でファイルが終わっています。途中で切れていませんか？）",
    "bvh.data_not_number": "{line} 行目: {token} は数値ではありません",
    "bvh.data_not_finite": "{line} 行目: {token} は有限の数値ではありません",
    "bvh.frame_values_end": "{line} 行目: フレーム {frame} の値は {values} 個ですが、階層のチャンネルは {channels} 個です"
                            "（最後のフレームが途中で切れています。ファイルが途中で切れていませんか？）",
    "bvh.frame_values": "{line} 行目: フレーム {frame} の値は {values} 個ですが、階層のチャンネルは {channels} 個です",
    "bvh.data_range": "{line} 行目: {token} が範囲外です（±{limit:g} を超えています）。BVH ファイルですか？",
    "bvh.data_unreadable": "モーションデータを数値として読めません",
    "bvh.no_data": "ヘッダーには {frames} フレームとありますが、その後にモーションデータがありません（ファイルが途中で切れていませんか？）",
    "bvh.truncated": "ヘッダーには {frames} フレームとありますが、データは {found} フレームしかありません（ファイルが途中で切れていませんか？）",
    "bvh.too_large_memory": "大きすぎてメモリーに読み込めません",
    "bvh.folder": "フォルダーです。BVH ファイルではありません",
    "bvh.too_large_file": "大きすぎます（{size:,.0f} MB。読み込める BVH ファイルは {limit} MB までです）",
    "bvh.empty": "空のファイルです",
    "bvh.blank": "空白しかありません。BVH データがありません",
    "bvh.names_encoding": "{path}: ボーン名が UTF-8 でも Shift-JIS でもありません。{encoding} として読んだため、"
                          "名前が化けているかもしれません",
    "bvh.no_hierarchy": "BVH ファイルではありません（HIERARCHY で始まっていません）",
    "bvh.no_frames_line": "{line} 行目: MOTION の後に 'Frames:' / 'Frame Time:' がありません（ファイルが途中で切れていませんか？）",
    "bvh.expected_frames": "{line} 行目: 'Frames:' か 'Frame Time:' があるはずですが、{token} です",
    "bvh.frames_not_int": "{line} 行目: Frames は整数でなければなりませんが、{value:g} です",
    "bvh.frame_time_range": "{line} 行目: Frame Time は {low:g}〜{high:g} 秒（毎秒 {fps_low:g}〜{fps_high:g} フレーム）"
                            "でなければなりませんが、{value:g} です",
    "bvh.no_channels": "CHANNELS のあるボーンがないため、モーションが入っていません",
    "bvh.zero_frames": "{line} 行目: Frames: 0 でデータもありません。モーションが入っていません",
    "bvh.more_frames": "{path}: ヘッダーには {frames} フレームとありますが、ファイルには {found} フレームあります。"
                       "{found} フレームすべてを読み込みました",
    "bvh.too_large_frames": "大きすぎます: {frames:,} フレーム × {joints:,} ボーン"
                            "（読み込めるのは {limit:,} ボーン・フレームまでです。テイクを分割してください）",
    "retarget.key_joints": "主要なボーンが見つかりません: {missing}（ファイル内のボーン名: {names}）",
    "retarget.degenerate": "リターゲットできません: スケルトンかモーションが退化しています"
                           "（長さ 0 のボーンや重なった関節があるため、ポーズが定まりません）",
    "retarget.zero_legs": "脚の長さが 0 です（股関節、膝、足首が重なっています）",
    "retarget.too_large": "大きすぎて、使えるメモリーではリターゲットできません",
    "retarget.failed": "リターゲットできません（{error}）。このファイルを報告してください",
    "tempo.no_periodicity": "動きにはっきりした周期がありません",
    "tempo.octave": "{rival:.0f} BPM も {bpm:.0f} BPM とほぼ同じくらい合います",
    "tempo.uncertain": "{path}: モーションのテンポが不確かです（{reason}）。{bpm:.1f} BPM として扱います。"
                       "違う場合は --bpm N --first-beat 秒 で指定してください。",
    "tempo.uncertain_take": "このテイク: モーションのテンポが不確かです（{reason}）。{bpm:.1f} BPM として扱います。"
                            "違う場合は --bpm N --first-beat 秒 で指定してください。",
    "list": "{a}、{b}",
    # the motion library
    "import.model_unusable": "モデル {model} では読めません: {problem}",
    "song_take.no_bar": "曲 {song} の小節がひとつもこのテイクに収まりません（オフセット {offset:.3f} 秒）。"
                        "正しいオフセットを --offset 秒 で指定してください",
    "song_take.ambiguous": "曲の中の位置は {offset:.3f} 秒で合い、{rival:.3f} 秒でもほぼ同じくらい合います",
    "song_take.no_fit": "曲の中のどの位置も動きに合いません",
    "song_take.uncertain": "{path}: {reason}。{offset:.3f} 秒として扱います。違う場合は --offset 秒 で指定してください。",
    "song_take.poor_fit": "{path}: いちばん合う位置（{offset:.3f} 秒）でも、動きの拍のうち曲の拍に合うのは "
                          "{share:.0%} だけです。曲は合っていますか？",
    "song_take.changed": "{path}: 曲 {song} が取り込んだ後に変わっています（新しい曲の拍を使います）",
    "song_take.song_unusable": "曲 {song} が使えません: {problem}",
    "import.not_regular": "通常のファイルではありません（パイプやデバイス？）",
    "import.not_found": "ファイルもフォルダーもありません",
    "import.failed": "取り込めません（{error}）",
    "library.replaced": "開いている間にライブラリファイルが移動、置き換え、または削除されたため、これ以上保存できません。"
                        "ライブラリを開き直してください",
    "library.take_too_short": "{bpm:.0f} BPM では 4 拍のセグメント 1 つ分にも足りません（{frames} フレーム、{fps:g} fps）",
    "library.disagree": "ライブラリが壊れています（セグメントと特徴量が一致しません: {error}）。元の BVH ファイルから再構築してください",
    "library.take_unreadable": "ライブラリが壊れています（テイク {take} のモーションが読めません: {error}）。"
                               "元の BVH ファイルから再構築してください",
    "library.folder": "フォルダーです。ライブラリファイルではありません。motions.sqlite のようなファイル名を選んでください",
    "library.no_folder": "ライブラリを置くフォルダーがありません",
    "library.not_regular": "通常のファイルではありません（デバイスやパイプ？）。ライブラリファイルを選んでください",
    "library.cannot_read": "ライブラリファイルを読み込めません（{reason}）",
    "library.empty": "ライブラリファイルが空です（0 バイト）。{count} 個の BVH ファイルから作られたものなので、"
                     "それらから再構築してください",
    "library.not_sqlite": "Furitsuke のライブラリではありません（SQLite データベースではありません）。"
                          "ライブラリファイルを選ぶか、BVH ファイルからライブラリを再構築してください",
    "library.foreign": "SQLite データベースですが、Furitsuke のライブラリではありません。"
                       "ライブラリファイルを選んでください（新しく作るなら新しいファイル名を）",
    "library.bad_version": "ライブラリが壊れています（スキーマバージョン {version}）。元の BVH ファイルから再構築してください",
    "library.newer": "新しい Furitsuke で作られています（ライブラリのスキーマバージョン {version}。このバージョンは {ours} まで"
                     "読めます）。開くには Furitsuke を更新するか、このバージョンで BVH ファイルから再構築してください",
    "library.check_one": "ライブラリファイルが壊れています（整合性チェックで問題が 1 件見つかりました）。"
                         "元の BVH ファイルから再構築してください",
    "library.check_many": "ライブラリファイルが壊れています（整合性チェックで問題が {count} 件見つかりました）。"
                          "元の BVH ファイルから再構築してください",
    "library.locked": "別のプログラム（別の Furitsuke？）が使用中です。そちらでライブラリを閉じるか、"
                      "処理が終わるのを待ってからやり直してください",
    "library.corrupt": "ライブラリファイルが壊れています（データベースとして読めません）。元の BVH ファイルから再構築してください",
    "library.moved": "開いている間にライブラリファイルが移動または削除されたため、これ以上保存できません。"
                     "ライブラリを開き直してください",
    "library.disk_full": "ライブラリに書き込めません: ディスクがいっぱいです。空きを作ってからやり直してください"
                         "（それまでに取り込んだものは残っています）",
    "library.readonly_open": "ライブラリを開けません: ファイルかフォルダーが読み取り専用です（Furitsuke は作業ファイルを"
                             "隣に書き込みます）。書き込めるようにするか、ライブラリを別のフォルダーにコピーしてください",
    "library.readonly": "ライブラリに書き込めません: ファイルかフォルダーが読み取り専用です。"
                        "書き込めるようにするか、別のフォルダーのライブラリを使ってください",
    "library.cannot_create": "ライブラリファイルを作れません（フォルダーが読み取り専用か、アクセスできませんか？）。"
                             "書き込めるフォルダーのライブラリを選んでください",
    "library.cannot_open": "ライブラリファイルを開けません（フォルダーが読み取り専用か、アクセスできませんか？）。"
                           "書き込めるフォルダーのライブラリを選んでください",
    "library.write_io": "ライブラリに書き込めません（{error}）。ディスクがいっぱいか故障しているかもしれません。"
                        "空きを作ってからやり直してください（それまでに取り込んだものは残っています）",
    "library.read_io": "ライブラリファイルを読み込めません（{error}）。ディスクを確認してやり直してください",
    "library.other": "ライブラリを使えません（{error}）",
    "library.foreign_rebuild": "別のプログラムの SQLite データベースで、壊れたライブラリではありません。"
                               "Furitsuke はこのファイルを移動しません。ライブラリには別のファイルを選んでください",
    "library.cannot_rebuild": "ここではライブラリを再構築できません（{reason}）",
    "rebuild.missing_source": "ファイルがありません（移動または削除された？）。再構築するには --from フォルダー で"
                              "場所を指定するか、後でもう一度取り込んでください",
    "rebuild.source_changed": "{path}: ライブラリに取り込んだ後に変更されています（新しい内容を使います）",
    # searching and generating
    "compose.bar_outside": "小節 {bar} は曲の範囲外です（小節 0〜{last}）",
    "compose.unknown_segment": "不明なセグメント ID {id}",
    "compose.no_path": "{reason}",
    "session.not_session": "検索セッション: Furitsuke の検索セッションではありません",
    "session.newer": "検索セッション: スキーマバージョン {version} はこのプログラムが読めるもの（{ours}）より新しいです",
    "session.missing": "検索セッション: 項目 {entry} がないか不明です",
    "session.bad": "検索セッション: {reason}",
    "session.inconsistent": "検索セッション: shown/good/pages が履歴と一致しません",
    # project files (engine/project.py)
    "project.not_project": "Furitsuke のプロジェクトではありません（format \"furitsuke-project\" がありません）",
    "project.bad_version": "プロジェクトの schema_version {version} が正しくありません",
    "project.newer": "新しい Furitsuke で保存されたプロジェクトです（スキーマバージョン {version}。このバージョンは {ours} まで"
                     "読めます）。Furitsuke を更新してください。",
    "project.migration": "プロジェクトが壊れています（バージョン {version} のデータ: {error}）",
    "project.damaged": "プロジェクトが壊れています: {error}",
    "project.unknown_moves": "{where} で使われているモーション {move} がライブラリ{library}にありません"
                             "（不明なモーション {count} 個。ライブラリが再構築か置き換えされていませんか？）",
    "project.where_bar": "小節 {bar}",
    "project.where_search": "小節 {bar} の検索",
    "project.where_dance": "ダンス",
    "project.where_dancer": "{dancer}: {where}",
    "project.where_group_move": "小節 {first}〜{last} のグループムーブ",
    "project.no_dancer": "プロジェクトにダンサー {dancer} はいません（いるのは {names}）",
    "project.folder": "フォルダーです。プロジェクトファイルではありません",
    "project.too_large": "{size:.0f} MB あり、Furitsuke のプロジェクトにしては大きすぎます",
    "project.cannot_read": "読み込めません（{reason}）",
    "project.empty": "空のファイルです（プロジェクトのデータがありません）。途中で切れたのかもしれません",
    "project.binary": "テキストファイルではありません（バイナリデータが入っています）",
    "project.not_utf8": "テキストファイルではありません（UTF-8 ではありません）",
    "project.json_cut": "正しい JSON ではありません（{line} 行目: {error}）（ファイルが途中で切れているかもしれません）",
    "project.json": "正しい JSON ではありません（{line} 行目: {error}）",
    "project.too_deep": "Furitsuke のプロジェクトではありません（入れ子が深すぎます）",
    "project.huge_number": "使える JSON ファイルではありません（何千桁もある数値が入っています）",
    "project.bad_json": "使える JSON ファイルではありません（{error}）",
    "project.no_dance": "プロジェクトに生成したダンスがありません（生成してから保存してください）",
    "project.group_no_dance": "ダンサー {name} には生成したダンスがありません（生成してから保存してください）",
    "project.dance_bars": "保存されたダンスは {saved} 小節ですが、曲は今 {bars} 小節です。エディターで開いてもう一度生成してください",
    "project.no_library": "プロジェクトのモーションライブラリ {file} が見つかりません",
    "project.no_song": "プロジェクトの曲 {file} が見つかりません",
    # VMD motions and PMX/PMD models (import and export)
    "vmd.folder": "フォルダーです。VMD ファイルではありません",
    "vmd.too_large": "VMD モーションにしては大きすぎます（1 GiB 超）",
    "vmd.not_found": "ファイルがありません",
    "vmd.cannot_read": "読み込めません: {reason}",
    "vmd.empty": "空のファイルです",
    "vmd.signature": "VMD ファイルではありません（'Vocaloid Motion Data' で始まっていません）",
    "vmd.version": "未知の VMD バージョン '{version}' です（読めるのは 0002 と、古い 'file' ヘッダーです）",
    "vmd.header_cut": "VMD が途中で切れています: ヘッダーの中で終わっていて、ボーンのキーがありません",
    "vmd.bones_cut": "VMD が途中で切れています: ヘッダーではボーンのキーが {count} 個ですが、ファイルには {room} 個分しかありません",
    "vmd.no_bones": "ボーンのキーがありません（表情・カメラ・照明のモーションで、ダンスではありません）",
    "vmd.count_cut": "VMD が途中で切れています: {section} の数の途中で終わっています",
    "vmd.section_cut": "VMD が途中で切れています: {section} のレコードは {count} 個のはずですが、その前にファイルが終わっています",
    "vmd.model_name": "{path}: モデル名が Shift-JIS ではありません。読めない文字は置き換えました",
    "vmd.no_standard_bones": "MMD の標準ボーンのキーが 1 つもありません（含まれるボーン: {bones}）",
    "vmd.ik_cut": "VMD が途中で切れています: IK のレコードの途中で終わっています",
    "vmd.key_not_finite": "ボーンのキー {key}（{bone}、フレーム {frame}）に有限でない値があります",
    "vmd.key_far": "ボーンのキー {key}（{bone}、フレーム {frame}）が {units:.3g} 移動しています。どんなステージよりも遠すぎます（上限 1e6）",
    "vmd.key_late": "ボーンのキー {key}（{bone}）がフレーム {frame} にあります。30 fps で 2 時間（フレーム {limit}）を超えています",
    "vmd.zero_rotation": "{path}: 回転が 0 のボーンのキーが {count} 個あります。回転なしとして読みました",
    "vmd.bone_names": "{path}: Shift-JIS でないボーン名が {count} 個あります。読めない文字は置き換えました",
    "vmd.dropped_bones": "{path}: 読み込む骨格にない体のボーン {count} 個のキー {keys} 個は無視しました（MMD もモデルにないボーンのキーは無視します）: {bones}",
    "vmd.dropped_more": "ほか {count} 個",
    "vmd.too_large_memory": "大きすぎて、使えるメモリーでは取り込めません",
    "vmd.degenerate": "取り込めません: モーションが退化しています（有限でない値があります）",
    "model.cut": "モデルが途中で切れています: データの途中、{byte} バイト目で終わっています",
    "model.count": "モデルが壊れています: {what} が {count} 個あることになっていますが、ファイルに収まりません",
    "model.too_large": "モデルにしては大きすぎます（1 GiB 超）",
    "model.not_found": "ファイルがありません",
    "model.folder": "フォルダーです。モデルファイルではありません",
    "model.cannot_read": "読み込めません: {reason}",
    "model.empty": "空のファイルです",
    "model.signature": "PMX / PMD モデルではありません（'PMX ' でも 'Pmd' でも始まっていません）",
    "model.version": "PMX バージョン {version:g} は 2.0 でも 2.1 でもありません",
    "model.globals": "PMX のヘッダーが壊れています（グローバル値が 8 個未満）",
    "model.index_sizes": "PMX のヘッダーが壊れています（インデックスサイズは 1、2、4 のどれかです）",
    "model.weight_type": "PMX が壊れています: 不明なウェイトの種類 {kind}",
    "model.no_bones": "モデルにボーンがありません",
    "model.not_humanoid": "人型の MMD モデルではありません: 標準ボーン {bones} がありません",
    "model.zero_legs": "モデルの脚の長さが 0 です（足、ひざ、足首が重なっています）",
    # beat grid files
    "grid.edit": "拍グリッドの修正を適用できません: {error}",
    "grid.bad": "拍グリッドのファイルではありません: {why}",
    "grid.not_json": "拍グリッドのファイルではありません（JSON ではありません: {error}）",
    # progress of long jobs
    "progress.decoding": "デコード中",
    "progress.beats": "拍を検出中",
    "progress.bars": "小節を検出中",
    "progress.reading": "{name} を読み込み中",
    "progress.importing": "{name} を取り込み中",
    "progress.replacing": "ライブラリを置き換えています",
    "progress.successors": "つながりの表を作成中",
    "progress.choosing": "モーションを選んでいます",
    "progress.rendering": "ダンスを組み立てています",
    "progress.planning_dancer": "ダンサー {number}/{count} のモーションを選んでいます",
    "progress.placing": "ダンサーをステージに配置しています",
    "progress.stepping": "移動中のステップを付けています",
    # group moves (engine/group/routine.py): why a routine cannot start on a bar
    "routine.alone": "{take} は一人で踊られたテイクです: どのルーティンにも入っていません",
    "routine.no_partner_move": "{take} と一緒に踊られた {partner} には、このモーションが始まるテイクの {seconds:.2f} 秒にモーションがありません",
    "routine.member_count": "ルーティンのダンサーは {members} 人で、{dancers} 人ではありません",
    "routine.take_ends": "{take} はグループムーブより {bars} 小節早く終わります",
    "progress.demo_song": "デモの曲を作成中",
    "progress.demo_moves": "デモのモーションを作成中",
    "progress.demo_move": "モーション {name} を作成しました",
    "progress.demo_ready": "デモの準備ができました",
    "progress.done": "完了",
    "progress.vmd_retime": "VMD: 30 fps に変換中",
    "progress.vmd_mapping": "VMD: MMD のボーンに割り当て中",
    "progress.building": "{format}: 作成中",
    "progress.writing": "{format}: 書き出し中",
    "progress.written": "{format} を書き出しました",
    # the format table (engine/formats/table.py): File ▸ Export's formats, hints and options
    "format.vmd": "VMD — MikuMikuDance（MMD）",
    "format.vmd.hint": "MMD では、モデルを選んで ファイル ▸ モーションデータ読込 で開きます。フレーム 0 が曲の先頭です。",
    "format.vmd.arm_angle": "腕の角度（A スタンス）",
    "format.vmd.leg_ik": "脚",
    "format.vmd.leg_ik.off": "脚は FK、IK オフ（three.js では足が引っ張られる）",
    "format.vmd.leg_ik.baked": "足の位置に IK ターゲットを焼き込む（既定・どのプレイヤーでも同じ）",
    "format.vmd.model": "MMD モデル",
    "format.vmd.model.placeholder": "任意: 基本姿勢と脚の長さを読むモデルの .pmx",
    "format.vmd.read_model": "このモーションを作ったモデル（PMX/PMD）",
    "format.vrma": "VRMA — VRM アバター（VRoid、three-vrm）",
    "format.vrma.hint": "VRM アバター向け: VRM アニメーションとして読み込みます（three-vrm、VRoid のアプリ）。",
    "format.glb": "GLB — Blender、Unity、Godot、three.js",
    "format.glb.hint": ("Blender では ファイル ▸ インポート ▸ glTF 2.0（シーンは 30 fps）: ダンス付きのアーマチュアになります。"
                        "Debian 12 の Blender 3.4 は人形のメッシュで失敗します（numpy has no attribute 'bool'）: "
                        "その場合はインポート画面の「シェーディング」を「スムーズシェーディング」にしてください。"),
    "format.glb.mesh": "簡単な人形のメッシュを入れる",
    "format.bvh": "BVH — モーションキャプチャーのツール",
    "format.bvh.hint": ("センチメートル単位の BVH。モーションキャプチャーのツール向けです。"
                        "Debian 12 の Blender 3.4 は BVH を読み込めません（invalid mode: 'rU'）: GLB で書き出してください。"),
    "format.csv": "CSV — 解析用の関節位置（pandas、R、表計算）",
    "format.csv.hint": "1 フレーム 1 行: 秒単位の時刻、続いて各関節の x, y, z（メートル、Y が上）。",
}

TABLES = {"ja": JA}


def text(message, language: str | None = None) -> str:
    """``message`` (a Message, or any text) in ``language`` (default: the
    editor's). A code without a sentence in that language, or plain text,
    stays as the engine wrote it."""
    if not isinstance(message, Message):
        return str(message)
    language = language or i18n.current_language()
    template = TABLES.get(language, {}).get(message.code)
    if template is None:
        return str(message)
    params = {k: text(v, language) if isinstance(v, Message) else v for k, v in message.params.items()}
    return format_text(template, **params)


def stored_text(stored, language: str | None = None) -> str:
    """A message kept as JSON with a take (``engine.library.take_listing``), in ``language``."""
    from engine.messages import message_from_json

    return text(message_from_json(stored), language)


def error_text(err: BaseException, language: str | None = None) -> str:
    """An engine error as one sentence for the user: ``path: problem`` (or the
    problem alone), the problem in the editor's language."""
    problem = getattr(err, "problem", None)
    if problem is None:
        return str(err)
    said = text(problem, language)
    path = getattr(err, "path", None)
    return f"{path}: {said}" if path else said
