<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="ja" sourcelanguage="en">
<context>
    <name>i18n</name>
    <message>
        <source>bar {bar}</source>
        <translation>{bar} 小節目</translation>
    </message>
    <message>
        <source>bars {first}–{last}</source>
        <translation>{first}〜{last} 小節目</translation>
    </message>
    <message>
        <source>Lock {bars}</source>
        <translation>{bars}をロック</translation>
    </message>
    <message>
        <source>Unlock {bars}</source>
        <translation>{bars}のロックを解除</translation>
    </message>
    <message>
        <source>Clear {bars}</source>
        <translation>{bars}をクリア</translation>
    </message>
    <message>
        <source>Something different in bar {bar}</source>
        <translation>{bar} 小節目で違う動きを表示</translation>
    </message>
    <message>
        <source>Search bar {bar}</source>
        <translation>{bar} 小節目を検索</translation>
    </message>
    <message>
        <source>(search {number})</source>
        <translation>（{number} 回目の検索）</translation>
    </message>
    <message>
        <source>Set bar {bar} to segment {segment}</source>
        <translation>{bar} 小節目を {segment} に設定</translation>
    </message>
    <message>
        <source>More like segment {segment} in bar {bar}</source>
        <translation>{bar} 小節目でセグメント {segment} に似たモーションを検索</translation>
    </message>
    <message>
        <source>Mark segment {segment} not like this in bar {bar}</source>
        <translation>{bar} 小節目のセグメント {segment} に「似ていない」を付ける</translation>
    </message>
    <message>
        <source>Take back not like this on segment {segment} in bar {bar}</source>
        <translation>{bar} 小節目のセグメント {segment} の「似ていない」を外す</translation>
    </message>
    <message>
        <source>Mark segment {segment} good in bar {bar}</source>
        <translation>{bar} 小節目のモーション {segment} に「良い」を付ける</translation>
    </message>
    <message>
        <source>Unmark segment {segment} in bar {bar}</source>
        <translation>{bar} 小節目のモーション {segment} の「良い」を外す</translation>
    </message>
    <message>
        <source>Generate dance</source>
        <translation>ダンスを生成</translation>
    </message>
    <message>
        <source>Move beat {beat}</source>
        <translation>{beat} 拍目を移動</translation>
    </message>
    <message>
        <source>Insert beat at {seconds} s</source>
        <translation>{seconds} 秒に拍を挿入</translation>
    </message>
    <message>
        <source>Delete beat {beat}</source>
        <translation>{beat} 拍目を削除</translation>
    </message>
    <message>
        <source>Tempo {bpm} BPM from bar {bar}</source>
        <translation>{bar} 小節目からテンポ {bpm} BPM</translation>
    </message>
    <message>
        <source>Double tempo</source>
        <translation>テンポを倍に</translation>
    </message>
    <message>
        <source>Halve tempo</source>
        <translation>テンポを半分に</translation>
    </message>
    <message>
        <source>Tap tempo ({number} taps)</source>
        <translation>タップテンポ（{number} 回）</translation>
    </message>
    <message>
        <source>Change beat grid</source>
        <translation>拍グリッドを変更</translation>
    </message>
    <message>
        <source>{bpm} BPM</source>
        <translation>{bpm} BPM</translation>
    </message>
    <message>
        <source>first downbeat {seconds} s</source>
        <translation>最初の強拍 {seconds} 秒</translation>
    </message>
    <message>
        <source>Change beat grid ({change})</source>
        <translation>拍グリッドを変更（{change}）</translation>
    </message>
    <message>
        <source>Change settings</source>
        <translation>設定を変更</translation>
    </message>
    <message>
        <source>Something went wrong: {problem} (details in {log})</source>
        <translation>問題が発生しました: {problem}（詳細は {log}）</translation>
    </message>
    <message>
        <source>Restore unsaved changes?</source>
        <translation>保存していない変更を復元しますか？</translation>
    </message>
    <message>
        <source>Furitsuke did not close properly last time. Restore the unsaved changes?</source>
        <translation>前回 Furitsuke は正しく終了しませんでした。保存していない変更を復元しますか？</translation>
    </message>
    <message>
        <source>Starting…</source>
        <translation>起動しています…</translation>
    </message>
    <message>
        <source>{take}, move {index} (mirrored)</source>
        <translation>{take}、モーション {index}（左右反転）</translation>
    </message>
    <message>
        <source>{take}, move {index}</source>
        <translation>{take}、モーション {index}</translation>
    </message>
    <message>
        <source>frames {first}–{last}</source>
        <translation>フレーム {first}〜{last}</translation>
    </message>
    <message>
        <source>☆ Good</source>
        <translation>☆ 良い</translation>
    </message>
    <message>
        <source>★ Good</source>
        <translation>★ 良い</translation>
    </message>
    <message>
        <source>Mark this move as one you like; Search then finds more like it</source>
        <translation>このモーションに「良い」の印を付けます。検索すると、これに似たモーションが見つかります</translation>
    </message>
    <message>
        <source>Not like this: Search then shows fewer moves like this one</source>
        <translation>似ていない：次の検索では、これに似たモーションを減らします</translation>
    </message>
    <message>
        <source>More like this: six moves like this one, now</source>
        <translation>これに似たもの：これに似たモーションを今すぐ 6 個表示します</translation>
    </message>
    <message>
        <source>like your ★ {move}</source>
        <translation>★ {move} に似ている</translation>
    </message>
    <message>
        <source>fits this bar&apos;s loudness</source>
        <translation>この小節の音量に合う</translation>
    </message>
    <message>
        <source>♪ loudness</source>
        <translation>♪ 音量</translation>
    </message>
    <message>
        <source>✦ new</source>
        <translation>✦ 新しい</translation>
    </message>
    <message>
        <source>something new</source>
        <translation>新しいもの</translation>
    </message>
    <message>
        <source>Search</source>
        <translation>検索</translation>
    </message>
    <message>
        <source>Show six new candidates, chosen from the ones you marked good</source>
        <translation>「良い」を付けたモーションをもとに、新しい候補を 6 つ表示します</translation>
    </message>
    <message>
        <source>Something different</source>
        <translation>違う動き</translation>
    </message>
    <message>
        <source>Show six candidates unlike every one shown for this bar; your marks stay</source>
        <translation>この小節でこれまでに表示したどれとも違う候補を 6 つ表示します（付けた印はそのまま残ります）</translation>
    </message>
    <message>
        <source>Set</source>
        <translation>決定</translation>
    </message>
    <message>
        <source>Assign the selected candidate to the selected bar and lock it</source>
        <translation>選んだ候補を選んだ小節に入れて、ロックします</translation>
    </message>
    <message>
        <source>Focus</source>
        <translation>絞り込み</translation>
    </message>
    <message>
        <source>Bar {bar}</source>
        <translation>{bar} 小節目</translation>
    </message>
    <message>
        <source>Bars {first}–{last}</source>
        <translation>{first}〜{last} 小節目</translation>
    </message>
    <message>
        <source>first page</source>
        <translation>最初の候補</translation>
    </message>
    <message>
        <source>search {number}</source>
        <translation>{number} 回目の検索</translation>
    </message>
    <message>
        <source>{count} marked good</source>
        <translation>「良い」: {count} 個</translation>
    </message>
    <message>
        <source>locked</source>
        <translation>ロック</translation>
    </message>
    <message>
        <source>generated</source>
        <translation>自動生成</translation>
    </message>
    <message>
        <source>set</source>
        <translation>決定済み</translation>
    </message>
    <message>
        <source>now: {move} ({how})</source>
        <translation>現在: {move}（{how}）</translation>
    </message>
    <message>
        <source>finding candidates…</source>
        <translation>候補を探しています…</translation>
    </message>
    <message>
        <source>Open a song to start.</source>
        <translation>まず曲を開いてください。</translation>
    </message>
    <message>
        <source>Import a BVH folder to get candidate moves.</source>
        <translation>BVH フォルダーを取り込むと、候補のモーションが出ます。</translation>
    </message>
    <message>
        <source>Click a bar on the timeline to see candidates.</source>
        <translation>タイムラインの小節をクリックすると、候補が出ます。</translation>
    </message>
    <message>
        <source>Beat Grid</source>
        <translation>拍グリッド</translation>
    </message>
    <message>
        <source>Correct the bar grid when the detected beats are off. Bars then follow the new grid (undoable).</source>
        <translation>検出した拍がずれているときに、小節の区切りを直します。小節は新しいグリッドに合わせて並び直します（元に戻せます）。</translation>
    </message>
    <message>
        <source>Set tempo by hand</source>
        <translation>テンポを手で指定</translation>
    </message>
    <message>
        <source>Set first downbeat by hand</source>
        <translation>最初の強拍を手で指定</translation>
    </message>
    <message>
        <source>Project Settings</source>
        <translation>プロジェクト設定</translation>
    </message>
    <message>
        <source>Left: Search picks moves whose energy matches the bar&apos;s music. Right: Search picks varied moves, like the ones you marked Good.</source>
        <translation>左: 小節の曲の勢いに合うモーションを検索します。右: 「良い」を付けたものに似た、さまざまなモーションを検索します。</translation>
    </message>
    <message>
        <source>music</source>
        <translation>曲</translation>
    </message>
    <message>
        <source>variety</source>
        <translation>多様さ</translation>
    </message>
    <message>
        <source>How strongly Generate picks calm moves for quiet bars and lively ones for loud bars (0: only how well the moves join, the paper&apos;s method)</source>
        <translation>生成のとき、静かな小節に落ち着いたモーション、大きな音の小節に激しいモーションをどれだけ選ぶか（0: つながりの良さだけ。論文の方法）</translation>
    </message>
    <message>
        <source>How Search tells moves alike. The shape of the move over its bar finds a move again when it is danced again; the paper&apos;s measure (eigenvectors of the poses) is kept for comparison.</source>
        <translation>検索がモーションの似かたを判断する方法です。小節を通した動きの形は、同じモーションが踊られたときにそれを見つけます。論文の尺度（ポーズの固有ベクトル）は比較のために残しています。</translation>
    </message>
    <message>
        <source>Search: music ↔ variety</source>
        <translation>検索: 曲 ↔ 多様さ</translation>
    </message>
    <message>
        <source>Search: moves alike by</source>
        <translation>検索：似かたの基準</translation>
    </message>
    <message>
        <source>Search: focus</source>
        <translation>検索：絞り込み</translation>
    </message>
    <message>
        <source>Generate: follow the music&apos;s loudness</source>
        <translation>生成: 曲の強弱に合わせる</translation>
    </message>
    <message>
        <source>Frame rate</source>
        <translation>フレームレート</translation>
    </message>
    <message>
        <source>{choice} (recommended)</source>
        <translation>{choice}（推奨）</translation>
    </message>
    <message>
        <source>the paper&apos;s (Eros)</source>
        <translation>論文の尺度（Eros）</translation>
    </message>
    <message>
        <source>the move&apos;s shape</source>
        <translation>動きの形</translation>
    </message>
    <message>
        <source>slow (the paper&apos;s)</source>
        <translation>ゆっくり（論文の方式）</translation>
    </message>
    <message>
        <source>gentle</source>
        <translation>おだやか</translation>
    </message>
    <message>
        <source>at once</source>
        <translation>すぐに</translation>
    </message>
    <message>
        <source>quick</source>
        <translation>すばやく</translation>
    </message>
    <message>
        <source>How fast pages narrow from variety to the moves you marked Good. Slow is the paper&apos;s schedule; quick found the wanted move most often in our tests.</source>
        <translation>候補が多様なものから「良い」を付けたモーションへどれだけ早く絞り込まれるか。ゆっくりは論文の方式、すばやくは私たちのテストで目的のモーションを最もよく見つけました。</translation>
    </message>
    <message>
        <source>Click a bar, press Search. To use your own, drop motion files (BVH, VMD) or a folder of them, and a song, onto the window.</source>
        <translation>小節をクリックして「検索」を押してください。自分のモーション（BVH・VMD のファイルかそのフォルダー）と曲をウィンドウにドロップすると、それを使えます。</translation>
    </message>
    <message>
        <source>Click to hide</source>
        <translation>クリックで閉じる</translation>
    </message>
    <message>
        <source>Candidates</source>
        <translation>候補</translation>
    </message>
    <message>
        <source>Timeline</source>
        <translation>タイムライン</translation>
    </message>
    <message>
        <source>&amp;New Project</source>
        <translation>新規プロジェクト(&amp;N)</translation>
    </message>
    <message>
        <source>&amp;Open Project…</source>
        <translation>プロジェクトを開く(&amp;O)…</translation>
    </message>
    <message>
        <source>&amp;Save</source>
        <translation>保存(&amp;S)</translation>
    </message>
    <message>
        <source>Save &amp;As…</source>
        <translation>名前を付けて保存(&amp;A)…</translation>
    </message>
    <message>
        <source>Open &amp;Song…</source>
        <translation>曲を開く(&amp;S)…</translation>
    </message>
    <message>
        <source>&amp;Quit</source>
        <translation>終了(&amp;Q)</translation>
    </message>
    <message>
        <source>&amp;Undo</source>
        <translation>元に戻す(&amp;U)</translation>
    </message>
    <message>
        <source>&amp;Redo</source>
        <translation>やり直し(&amp;R)</translation>
    </message>
    <message>
        <source>Undo</source>
        <translation>元に戻す</translation>
    </message>
    <message>
        <source>&amp;Export…</source>
        <translation>書き出し(&amp;E)…</translation>
    </message>
    <message>
        <source>Redo</source>
        <translation>やり直し</translation>
    </message>
    <message>
        <source>&amp;Clear Bar</source>
        <translation>小節をクリア(&amp;C)</translation>
    </message>
    <message>
        <source>&amp;Lock Bar</source>
        <translation>小節をロック(&amp;L)</translation>
    </message>
    <message>
        <source>Lock Bar</source>
        <translation>小節をロック</translation>
    </message>
    <message>
        <source>Unlock Bar</source>
        <translation>小節のロックを解除</translation>
    </message>
    <message>
        <source>U&amp;nlock Bar</source>
        <translation>小節のロックを解除(&amp;N)</translation>
    </message>
    <message>
        <source>&amp;Beat Grid…</source>
        <translation>拍グリッド(&amp;B)…</translation>
    </message>
    <message>
        <source>Project &amp;Settings…</source>
        <translation>プロジェクト設定(&amp;S)…</translation>
    </message>
    <message>
        <source>&amp;Play / Pause</source>
        <translation>再生 / 一時停止(&amp;P)</translation>
    </message>
    <message>
        <source>Play Selected &amp;Bars in a Loop</source>
        <translation>選んだ小節をループ再生(&amp;B)</translation>
    </message>
    <message>
        <source>Loop Bar</source>
        <translation>小節ループ</translation>
    </message>
    <message>
        <source>Mark Candidate {number} Good</source>
        <translation>候補 {number} に「良い」を付ける</translation>
    </message>
    <message>
        <source>Select Candidate {number}</source>
        <translation>候補 {number} を選ぶ</translation>
    </message>
    <message>
        <source>&amp;Import Motion Folder…</source>
        <translation>モーションフォルダーを取り込む(&amp;I)…</translation>
    </message>
    <message>
        <source>Import Motion &amp;Files…</source>
        <translation>モーションファイルを取り込む(&amp;F)…</translation>
    </message>
    <message>
        <source>Import Motion with Its So&amp;ng…</source>
        <translation>曲付きでモーションを取り込む(&amp;N)…</translation>
    </message>
    <message>
        <source>&amp;More Like This Bar&apos;s Move</source>
        <translation>この小節のモーションに似たものを検索(&amp;M)</translation>
    </message>
    <message>
        <source>More Like the Move &amp;Playing Now</source>
        <translation>再生中のモーションに似たものを検索(&amp;P)</translation>
    </message>
    <message>
        <source>&amp;Search</source>
        <translation>検索(&amp;S)</translation>
    </message>
    <message>
        <source>Something &amp;Different</source>
        <translation>違う動き(&amp;D)</translation>
    </message>
    <message>
        <source>S&amp;et</source>
        <translation>決定(&amp;E)</translation>
    </message>
    <message>
        <source>&amp;Generate</source>
        <translation>生成(&amp;G)</translation>
    </message>
    <message>
        <source>Cancel Job</source>
        <translation>処理を中止</translation>
    </message>
    <message>
        <source>Undo {action}</source>
        <translation>元に戻す: {action}</translation>
    </message>
    <message>
        <source>Redo {action}</source>
        <translation>やり直し: {action}</translation>
    </message>
    <message>
        <source>&amp;File</source>
        <translation>ファイル(&amp;F)</translation>
    </message>
    <message>
        <source>Recent &amp;Projects</source>
        <translation>最近使ったプロジェクト(&amp;P)</translation>
    </message>
    <message>
        <source>&amp;Edit</source>
        <translation>編集(&amp;E)</translation>
    </message>
    <message>
        <source>Beat Grid &amp;Edits</source>
        <translation>拍グリッドの編集(&amp;E)</translation>
    </message>
    <message>
        <source>&amp;Play</source>
        <translation>再生(&amp;P)</translation>
    </message>
    <message>
        <source>&amp;Candidates</source>
        <translation>候補(&amp;C)</translation>
    </message>
    <message>
        <source>&amp;View</source>
        <translation>表示(&amp;V)</translation>
    </message>
    <message>
        <source>&amp;Help</source>
        <translation>ヘルプ(&amp;H)</translation>
    </message>
    <message>
        <source>&amp;Getting Started</source>
        <translation>はじめに(&amp;G)</translation>
    </message>
    <message>
        <source>&amp;Keyboard Shortcuts</source>
        <translation>キーボードショートカット(&amp;K)</translation>
    </message>
    <message>
        <source>&amp;Where Your Data Lives</source>
        <translation>データの置き場所(&amp;W)</translation>
    </message>
    <message>
        <source>Main</source>
        <translation>メイン</translation>
    </message>
    <message>
        <source>Cancel</source>
        <translation>キャンセル</translation>
    </message>
    <message>
        <source>Demo</source>
        <translation>デモ</translation>
    </message>
    <message>
        <source>Untitled</source>
        <translation>無題</translation>
    </message>
    <message>
        <source>Press Generate to see the whole dance</source>
        <translation>「生成」を押すと、ダンス全体を見られます</translation>
    </message>
    <message>
        <source>  bar {bar}</source>
        <translation>  {bar} 小節目</translation>
    </message>
    <message>
        <source>&amp;Pause</source>
        <translation>一時停止(&amp;P)</translation>
    </message>
    <message>
        <source>▶  Play the demo</source>
        <translation>▶  デモを再生</translation>
    </message>
    <message>
        <source>&amp;Undo {action}</source>
        <translation>元に戻す(&amp;U): {action}</translation>
    </message>
    <message>
        <source>&amp;Redo {action}</source>
        <translation>やり直し(&amp;R): {action}</translation>
    </message>
    <message>
        <source>&amp;Language</source>
        <translation>言語(&amp;L)</translation>
    </message>
    <message>
        <source>Candidates Dance in &amp;Place</source>
        <translation>候補をその場で踊らせる(&amp;P)</translation>
    </message>
    <message>
        <source>No audio output: playing on a silent clock</source>
        <translation>音声を出力できません: 音なしで再生しています</translation>
    </message>
    <message>
        <source>Unknown error</source>
        <translation>不明なエラー</translation>
    </message>
    <message>
        <source>Furitsuke</source>
        <translation>Furitsuke</translation>
    </message>
    <message>
        <source>Audio (*.wav *.flac *.ogg *.mp3 *.oga *.aiff *.aif *.m4a);;All files (*)</source>
        <translation>音声 (*.wav *.flac *.ogg *.mp3 *.oga *.aiff *.aif *.m4a);;すべてのファイル (*)</translation>
    </message>
    <message>
        <source>Motion libraries (*.sqlite *.db);;All files (*)</source>
        <translation>モーションライブラリ (*.sqlite *.db);;すべてのファイル (*)</translation>
    </message>
    <message>
        <source>Model (PMX/PMD) the motion was made for</source>
        <translation>このモーションを作ったモデル（PMX/PMD）</translation>
    </message>
    <message>
        <source>MMD models (*.pmx *.pmd);;All files (*)</source>
        <translation>MMD モデル (*.pmx *.pmd);;すべてのファイル (*)</translation>
    </message>
    <message>
        <source>No model given: the VMD files are read on the standard MMD skeleton</source>
        <translation>モデルの指定なし: VMD ファイルは標準の MMD 骨格で読み込みます</translation>
    </message>
    <message>
        <source>Locate {name}…</source>
        <translation>{name} の場所を指定…</translation>
    </message>
    <message>
        <source>{path}: not found (or not a file)</source>
        <translation>{path}: 見つかりません（またはファイルではありません）</translation>
    </message>
    <message>
        <source>Every candidate of this bar has been shown.</source>
        <translation>この小節の候補はすべて表示しました。</translation>
    </message>
    <message>
        <source>Searching</source>
        <translation>検索中</translation>
    </message>
    <message>
        <source>Finding candidates</source>
        <translation>候補を探しています</translation>
    </message>
    <message>
        <source>Set bars {first}–{last} to {move}</source>
        <translation>{first}〜{last} 小節目を {move} に設定</translation>
    </message>
    <message>
        <source>Open a song and a library with moves before generating.</source>
        <translation>生成する前に、曲とモーションの入ったライブラリを開いてください。</translation>
    </message>
    <message>
        <source>The bars or settings changed while generating; press Generate again.</source>
        <translation>生成中に小節か設定が変わりました。もう一度「生成」を押してください。</translation>
    </message>
    <message>
        <source>Generating</source>
        <translation>生成中</translation>
    </message>
    <message>
        <source>Generate cancelled</source>
        <translation>生成を中止しました</translation>
    </message>
    <message>
        <source>Open Project</source>
        <translation>プロジェクトを開く</translation>
    </message>
    <message>
        <source>Furitsuke projects (*.furitsuke *.json)</source>
        <translation>Furitsuke プロジェクト (*.furitsuke *.json)</translation>
    </message>
    <message>
        <source>Open Song</source>
        <translation>曲を開く</translation>
    </message>
    <message>
        <source>Audio (*.wav *.flac *.ogg *.mp3)</source>
        <translation>音声 (*.wav *.flac *.ogg *.mp3)</translation>
    </message>
    <message>
        <source>Import Motion Folder</source>
        <translation>モーションフォルダーを取り込む</translation>
    </message>
    <message>
        <source>That take is not in the library open now</source>
        <translation>そのテイクは、いま開いているライブラリにはありません</translation>
    </message>
    <message>
        <source>Import Motion with Its Song</source>
        <translation>曲付きでモーションを取り込む</translation>
    </message>
    <message>
        <source>Motion files</source>
        <translation>モーションファイル</translation>
    </message>
    <message>
        <source>Song the motion was danced to</source>
        <translation>このモーションを踊った曲</translation>
    </message>
    <message>
        <source>Find the offset from the motion</source>
        <translation>オフセットをモーションから見つける</translation>
    </message>
    <message>
        <source> s</source>
        <translation> 秒</translation>
    </message>
    <message>
        <source>The time in the song at the take&apos;s first frame</source>
        <translation>テイクの最初のフレームが曲の何秒目か</translation>
    </message>
    <message>
        <source>Offset</source>
        <translation>オフセット</translation>
    </message>
    <message>
        <source>The takes are cut on the song&apos;s bars instead of the beats guessed from the body.</source>
        <translation>テイクは体の動きから推定した拍ではなく、曲の小節で区切ります。</translation>
    </message>
    <message>
        <source>Choose…</source>
        <translation>選択…</translation>
    </message>
    <message>
        <source>Import Motion Files</source>
        <translation>モーションファイルを取り込む</translation>
    </message>
    <message>
        <source>Motion files ({patterns})</source>
        <translation>モーションファイル ({patterns})</translation>
    </message>
    <message>
        <source>Nothing to export yet: press Generate first.</source>
        <translation>まだ書き出すものがありません。先に「生成」を押してください。</translation>
    </message>
    <message>
        <source>(none)</source>
        <translation>（なし）</translation>
    </message>
    <message>
        <source>Save changes to this project first?</source>
        <translation>先にこのプロジェクトの変更を保存しますか？</translation>
    </message>
    <message numerus="yes">
        <source>{song}: %n bars at {bpm} BPM</source>
        <translation>
            <numerusform>{song}: %n 小節、テンポ {bpm} BPM</numerusform>
        </translation>
    </message>
    <message>
        <source>Analysing {name}</source>
        <translation>{name} を解析中</translation>
    </message>
    <message>
        <source>Your moves go into your own library: {path}</source>
        <translation>取り込んだモーションは自分のライブラリに入ります: {path}</translation>
    </message>
    <message>
        <source>Importing motions</source>
        <translation>モーションを取り込み中</translation>
    </message>
    <message>
        <source>Exported {path}</source>
        <translation>{path} に書き出しました</translation>
    </message>
    <message>
        <source>Save Project</source>
        <translation>プロジェクトを保存</translation>
    </message>
    <message>
        <source>Furitsuke projects (*.furitsuke)</source>
        <translation>Furitsuke プロジェクト (*.furitsuke)</translation>
    </message>
    <message>
        <source>Saved {path}</source>
        <translation>{path} に保存しました</translation>
    </message>
    <message>
        <source>{path}: the project&apos;s motion library was not found</source>
        <translation>{path}: プロジェクトのモーションライブラリが見つかりません</translation>
    </message>
    <message>
        <source>{path}: the project&apos;s song was not found</source>
        <translation>{path}: プロジェクトの曲が見つかりません</translation>
    </message>
    <message>
        <source>The song file {name} has changed since the project was saved; bars may not match the music any more.</source>
        <translation>曲のファイル {name} は、プロジェクトを保存した後に変更されています。小節が曲と合わなくなっているかもしれません。</translation>
    </message>
    <message>
        <source>Found the moved files; save the project to remember where they are.</source>
        <translation>移動したファイルが見つかりました。新しい場所を覚えさせるには、プロジェクトを保存してください。</translation>
    </message>
    <message>
        <source>Opening {name}</source>
        <translation>{name} を開いています</translation>
    </message>
    <message>
        <source>Open the last autosave?</source>
        <translation>最後の自動保存を開きますか？</translation>
    </message>
    <message>
        <source>{problem}. Open the project&apos;s last autosave ({when}) instead? The damaged file is left as it is.</source>
        <translation>{problem}。代わりにこのプロジェクトの最後の自動保存（{when}）を開きますか？ 壊れたファイルはそのまま残します。</translation>
    </message>
    <message>
        <source>Moves missing from the library</source>
        <translation>ライブラリにないモーション</translation>
    </message>
    <message>
        <source>{path}: not a project, song (wav/flac/ogg/mp3), motion file ({motions}) or folder</source>
        <translation>{path}: プロジェクト、曲（wav/flac/ogg/mp3）、モーションファイル（{motions}）、フォルダーのどれでもありません</translation>
    </message>
    <message>
        <source>{problem}

Open the project anyway? The bars on missing moves ({count}) are emptied and a dance using them is dropped; the file is left as it is until you save.</source>
        <translation>{problem}

それでもプロジェクトを開きますか？ ないモーションを使う小節（{count}）は空にし、それを使うダンスは破棄します。保存するまでファイルはそのまま残ります。</translation>
    </message>
    <message>
        <source>Open, Emptying Those Bars</source>
        <translation>その小節を空にして開く</translation>
    </message>
    <message>
        <source>Open the Autosave</source>
        <translation>自動保存を開く</translation>
    </message>
    <message numerus="yes">
        <source>Rebuild from %n source files</source>
        <translation>
            <numerusform>元の %n 個のファイルから再構築</numerusform>
        </translation>
    </message>
    <message>
        <source>Retry</source>
        <translation>再試行</translation>
    </message>
    <message numerus="yes">
        <source>Rebuilding imports its %n BVH files again into a new library; the old file is kept beside it.</source>
        <translation>
            <numerusform>再構築では、%n 個の BVH ファイルを新しいライブラリにもう一度取り込みます。古いファイルは隣に残します。</numerusform>
        </translation>
    </message>
    <message>
        <source>Motion library cannot be opened</source>
        <translation>モーションライブラリを開けません</translation>
    </message>
    <message numerus="yes">
        <source>Rebuilt the library {name} from %n files</source>
        <translation>
            <numerusform>ライブラリ {name} を %n 個のファイルから再構築しました</numerusform>
        </translation>
    </message>
    <message>
        <source>; the old file is kept as {name}</source>
        <translation>。古いファイルは {name} として残してあります</translation>
    </message>
    <message numerus="yes">
        <source>The rebuilt library lacks %n files, e.g. {example}</source>
        <translation>
            <numerusform>再構築したライブラリには %n 個のファイルが入っていません。例: {example}</numerusform>
        </translation>
    </message>
    <message>
        <source>Rebuilding {name}</source>
        <translation>{name} を再構築中</translation>
    </message>
    <message>
        <source>Rebuild cancelled; the library was left as it was</source>
        <translation>再構築を中止しました。ライブラリは元のままです</translation>
    </message>
    <message>
        <source>Rebuilding the dance</source>
        <translation>ダンスを作り直しています</translation>
    </message>
    <message>
        <source>Exporting {name}</source>
        <translation>{name} を書き出し中</translation>
    </message>
    <message>
        <source>Preparing the demo…</source>
        <translation>デモを準備しています…</translation>
    </message>
    <message>
        <source>time (s): click to move the play head</source>
        <translation>時間（秒）: クリックで再生位置を移動</translation>
    </message>
    <message>
        <source>Click a bar to select it, shift-click for a range; click the waveform or the time ruler to move the play head; wheel or +/- to zoom, the scrollbar or a drag to scroll; drag the yellow dashed line to move the bar grid</source>
        <translation>小節をクリックで選択、Shift+クリックで範囲選択。波形か時間の目盛りをクリックで再生位置を移動。ホイールか +/- でズーム、スクロールバーかドラッグでスクロール。黄色の破線をドラッグで小節グリッドを移動</translation>
    </message>
    <message>
        <source>Fit song</source>
        <translation>曲全体</translation>
    </message>
    <message>
        <source>Show the whole song</source>
        <translation>曲全体を表示</translation>
    </message>
    <message>
        <source>First downbeat: drag to move the bar grid</source>
        <translation>最初の強拍: ドラッグで小節グリッドを移動</translation>
    </message>
    <message>
        <source>empty</source>
        <translation>空き</translation>
    </message>
    <message>
        <source>set and locked</source>
        <translation>決定・ロック</translation>
    </message>
    <message>
        <source>set, unlocked</source>
        <translation>決定・ロックなし</translation>
    </message>
    <message>
        <source>Export Dance</source>
        <translation>ダンスを書き出す</translation>
    </message>
    <message>
        <source>Format</source>
        <translation>形式</translation>
    </message>
    <message>
        <source>Browse…</source>
        <translation>参照…</translation>
    </message>
    <message>
        <source>File</source>
        <translation>ファイル</translation>
    </message>
    <message>
        <source>Export</source>
        <translation>書き出し</translation>
    </message>
    <message>
        <source>&lt;b&gt;Open a song&lt;/b&gt; (File ▸ Open Song…, or drop it on the window). Its beats and 4-beat bars appear on the timeline; Edit ▸ Beat Grid… corrects the tempo or the first downbeat. Drop a folder of BVH files on the window to add your own moves.</source>
        <translation>&lt;b&gt;曲を開く&lt;/b&gt;（ファイル ▸ 曲を開く…、またはウィンドウにドロップ）。タイムラインに拍と 4 拍ごとの小節が並びます。編集 ▸ 拍グリッド… でテンポや最初の強拍を直せます。BVH ファイルの入ったフォルダーをウィンドウにドロップすると、自分のモーションを追加できます。</translation>
    </message>
    <message>
        <source>&lt;b&gt;Click a bar&lt;/b&gt; on the timeline&apos;s bar strip. Six candidate moves loop in the previews, in time with that bar&apos;s music.</source>
        <translation>タイムラインの小節の帯で&lt;b&gt;小節をクリック&lt;/b&gt;します。6 つの候補モーションが、その小節の曲に合わせてプレビューでループします。</translation>
    </message>
    <message>
        <source>&lt;b&gt;Mark the ones you like ☆ Good and press Search&lt;/b&gt;: six new candidates follow your taste. Repeat until one is right, click it and press &lt;b&gt;Set&lt;/b&gt;: the bar gets that move and is locked.</source>
        <translation>&lt;b&gt;気に入ったものに ☆ 良い を付けて「検索」&lt;/b&gt;: 好みに合わせた新しい 6 つの候補が出ます。気に入るものが出るまで繰り返し、それをクリックして&lt;b&gt;「決定」&lt;/b&gt;を押すと、その小節にモーションが入ってロックされます。</translation>
    </message>
    <message>
        <source>&lt;b&gt;Press Generate&lt;/b&gt;: every bar you did not lock is filled with moves that join smoothly and match the music&apos;s loudness.</source>
        <translation>&lt;b&gt;「生成」を押す&lt;/b&gt;: ロックしていない小節が、なめらかにつながり曲の強弱に合うモーションで埋まります。</translation>
    </message>
    <message>
        <source>&lt;b&gt;Watch it&lt;/b&gt; (Space plays and pauses; click the waveform or the time ruler to jump there), lock the bars you like, search the others again, Generate again. Everything can be undone. &lt;b&gt;Save&lt;/b&gt; the project, and &lt;b&gt;export&lt;/b&gt; the dance with File ▸ Export… for the program it is for: VMD for MikuMikuDance, VRMA for VRM avatars, GLB for Blender or Unity, or BVH.</source>
        <translation>&lt;b&gt;見る&lt;/b&gt;（Space で再生 / 一時停止、波形か時間の目盛りをクリックでその位置へ）。気に入った小節をロックし、ほかを検索し直して、もう一度生成します。どの操作も元に戻せます。プロジェクトを&lt;b&gt;保存&lt;/b&gt;し、ファイル ▸ 書き出し… で使うソフトに合わせてダンスを&lt;b&gt;書き出し&lt;/b&gt;ます: MikuMikuDance には VMD、VRM アバターには VRMA、Blender や Unity には GLB、または BVH。</translation>
    </message>
    <message>
        <source>Select the previous / next bar</source>
        <translation>前 / 次の小節を選ぶ</translation>
    </message>
    <message>
        <source>← / → on the timeline</source>
        <translation>タイムラインで ← / →</translation>
    </message>
    <message>
        <source>Extend the selection</source>
        <translation>選択を広げる</translation>
    </message>
    <message>
        <source>Shift+click or Shift+← / →</source>
        <translation>Shift+クリック または Shift+← / →</translation>
    </message>
    <message>
        <source>Zoom the timeline</source>
        <translation>タイムラインをズーム</translation>
    </message>
    <message>
        <source>+ / − or the mouse wheel</source>
        <translation>+ / − またはマウスホイール</translation>
    </message>
    <message>
        <source>Frame the dancer</source>
        <translation>ダンサーを画面に収める</translation>
    </message>
    <message>
        <source>F or double-click in the view</source>
        <translation>F、またはビューをダブルクリック</translation>
    </message>
    <message>
        <source>your data folder (set FURITSUKE_HOME to move it)</source>
        <translation>データフォルダー（FURITSUKE_HOME で場所を変えられます）</translation>
    </message>
    <message>
        <source>your motion library: the moves you imported</source>
        <translation>モーションライブラリ: 取り込んだモーション</translation>
    </message>
    <message>
        <source>the built-in demo, made on first start</source>
        <translation>内蔵デモ（初回起動時に作られます）</translation>
    </message>
    <message>
        <source>song analyses, so a song opens at once the second time</source>
        <translation>曲の解析結果（2 回目からはすぐ開きます）</translation>
    </message>
    <message>
        <source>unsaved changes, offered back after a crash</source>
        <translation>保存していない変更（異常終了の後に復元を提案します）</translation>
    </message>
    <message>
        <source>a copy of each project as last saved</source>
        <translation>各プロジェクトの最後に保存した時点のコピー</translation>
    </message>
    <message>
        <source>what went wrong, for bug reports</source>
        <translation>問題の記録（不具合の報告用）</translation>
    </message>
    <message>
        <source>Projects (.furitsuke) and exported dances go wherever you save them. Deleting the data folder resets Furitsuke; the demo comes back on the next start.</source>
        <translation>プロジェクト（.furitsuke）と書き出したダンスは、保存した場所に置かれます。データフォルダーを消すと Furitsuke は初期状態に戻り、デモは次の起動で作り直されます。</translation>
    </message>
    <message>
        <source>Help</source>
        <translation>ヘルプ</translation>
    </message>
    <message>
        <source>Making a dance in five steps</source>
        <translation>ダンスを作る 5 つのステップ</translation>
    </message>
    <message>
        <source>Keyboard shortcuts</source>
        <translation>キーボードショートカット</translation>
    </message>
    <message>
        <source>Where your data lives</source>
        <translation>データの保存場所</translation>
    </message>
    <message>
        <source>Workflow</source>
        <translation>作業の流れ</translation>
    </message>
    <message>
        <source>Shortcuts</source>
        <translation>ショートカット</translation>
    </message>
    <message>
        <source>Your data</source>
        <translation>データの置き場所</translation>
    </message>
    <message numerus="yes">
        <source>%n places</source>
        <translation>
            <numerusform>%n か所</numerusform>
        </translation>
    </message>
    <message>
        <source>No motion files ({kinds}) in {where}</source>
        <translation>{where} にモーションファイル（{kinds}）がありません</translation>
    </message>
    <message numerus="yes">
        <source>Imported {done} of %n files; the library has {moves} moves</source>
        <translation>
            <numerusform>%n 個のうち {done} 個のファイルを取り込みました。ライブラリのモーションは {moves} 個です</numerusform>
        </translation>
    </message>
    <message>
        <source> ({count} already there)</source>
        <translation>（{count} 個は取り込み済み）</translation>
    </message>
    <message>
        <source>; {count} refused</source>
        <translation>。{count} 個は取り込めませんでした</translation>
    </message>
    <message>
        <source>; the tempo of {count} is uncertain: check it</source>
        <translation>。{count} 個のテイクはテンポが不確かです: 確認してください</translation>
    </message>
    <message>
        <source>≈{steps} steps per beat</source>
        <translation>1 拍あたり約 {steps} 歩</translation>
    </message>
    <message numerus="yes">
        <source>tempo shared with %n other takes</source>
        <translation>
            <numerusform>ほかの %n 個のテイクとテンポを共有</numerusform>
        </translation>
    </message>
    <message>
        <source> (given)</source>
        <translation>（指定）</translation>
    </message>
    <message>
        <source>given</source>
        <translation>指定</translation>
    </message>
    <message>
        <source>found</source>
        <translation>推定</translation>
    </message>
    <message>
        <source>, on its song {song} at {offset} s ({how})</source>
        <translation>、曲 {song} の {offset} 秒から（{how}）</translation>
    </message>
    <message>
        <source>uncertain</source>
        <translation>不確か</translation>
    </message>
    <message>
        <source>Tempo</source>
        <translation>テンポ</translation>
    </message>
    <message>
        <source>Level</source>
        <translation>拍の単位</translation>
    </message>
    <message>
        <source>Uncertain</source>
        <translation>不確か</translation>
    </message>
    <message>
        <source>Danced with</source>
        <translation>一緒に踊ったテイク</translation>
    </message>
    <message>
        <source>Check tempo…</source>
        <translation>テンポを確認…</translation>
    </message>
    <message>
        <source>Open Fix tempo… on this take: its own beats under a grid you can drag</source>
        <translation>このテイクで「テンポを修正…」を開きます: テイク自身の拍の上に、ドラッグできるグリッドを重ねます</translation>
    </message>
    <message>
        <source>Import</source>
        <translation>取り込み</translation>
    </message>
    <message>
        <source>Furitsuke imports motion files ending in {suffixes} (motion capture, MMD dances), in the folder and every folder inside it. Pick the folder that holds them.</source>
        <translation>Furitsuke が取り込むのは、フォルダーとその中のすべてのフォルダーにある {suffixes} で終わるモーションファイル（モーションキャプチャー、MMD のダンス）です。それらが入ったフォルダーを選んでください。</translation>
    </message>
    <message>
        <source>The refused files were not changed. Each line says why:</source>
        <translation>取り込めなかったファイルは変更していません。理由は各行のとおりです:</translation>
    </message>
    <message>
        <source>Why it was refused</source>
        <translation>取り込めなかった理由</translation>
    </message>
    <message>
        <source>What was guessed for each take (check the uncertain ones):</source>
        <translation>テイクごとに推定した内容（不確かなものは確認してください）:</translation>
    </message>
    <message>
        <source>OpenGL unavailable: {reason}</source>
        <translation>OpenGL を使えません: {reason}</translation>
    </message>
    <message>
        <source>not initialised</source>
        <translation>初期化されていません</translation>
    </message>
    <message>
        <source>smooth</source>
        <translation>なめらか</translation>
    </message>
    <message>
        <source>{count} abrupt</source>
        <translation>急なつなぎ {count} か所</translation>
    </message>
    <message>
        <source>mostly smooth</source>
        <translation>ほぼなめらか</translation>
    </message>
    <message numerus="yes">
        <source>Generated %n bars (joins: {joins})</source>
        <translation>
            <numerusform>%n 小節を生成しました（つなぎ: {joins}）</numerusform>
        </translation>
    </message>
    <message>
        <source>Tap at least {needed} beats in time with the music (you tapped {count}).</source>
        <translation>曲に合わせて {needed} 拍以上タップしてください（タップは {count} 回でした）。</translation>
    </message>
    <message>
        <source>Beat {beat}: drag to move it</source>
        <translation>{beat} 拍目：ドラッグで移動</translation>
    </message>
    <message>
        <source>Tempo from bar</source>
        <translation>小節からのテンポ</translation>
    </message>
    <message>
        <source>Tempo from bar {bar} on (BPM):</source>
        <translation>{bar} 小節目以降のテンポ（BPM）：</translation>
    </message>
    <message>
        <source>&amp;Tap Tempo</source>
        <translation>タップテンポ(&amp;T)</translation>
    </message>
    <message>
        <source>Finish Ta&amp;pping</source>
        <translation>タップを終える(&amp;P)</translation>
    </message>
    <message>
        <source>Tap tempo: {count} of {needed} taps · keep tapping on the beat</source>
        <translation>タップテンポ：{count} / {needed} 回 · 拍に合わせてタップを続けてください</translation>
    </message>
    <message>
        <source>Tap tempo: {count} of {needed} taps · {bpm} BPM</source>
        <translation>タップテンポ：{count} / {needed} 回 · {bpm} BPM</translation>
    </message>
    <message>
        <source>Tap tempo: {count} taps · {bpm} BPM · pause or press Shift+T to apply</source>
        <translation>タップテンポ：{count} 回 · {bpm} BPM · 手を止めるか Shift+T で適用</translation>
    </message>
    <message>
        <source>Tap tempo: {bpm} BPM from {count} taps · {bars} bars</source>
        <translation>タップテンポ：{count} 回のタップから {bpm} BPM · {bars} 小節</translation>
    </message>
    <message>
        <source>Now {bpm} BPM: the grid follows your {count} taps ({tapped} BPM) from {seconds} s (Tap Tempo).</source>
        <translation>現在 {bpm} BPM：グリッドは {seconds} 秒からの {count} 回のタップ（{tapped} BPM）に合わせています（タップテンポ）。</translation>
    </message>
    <message>
        <source>Beat edits since: {count}.</source>
        <translation>その後の拍の編集：{count} 件。</translation>
    </message>
    <message>
        <source>Detected: {bpm} BPM.</source>
        <translation>検出値：{bpm} BPM。</translation>
    </message>
    <message>
        <source>Now {bpm} BPM, with {count} beat-by-beat edits.</source>
        <translation>現在 {bpm} BPM（拍ごとの編集 {count} 件）。</translation>
    </message>
    <message>
        <source>Now {bpm} BPM.</source>
        <translation>現在 {bpm} BPM。</translation>
    </message>
    <message>
        <source>&amp;Insert Beat at Play Head</source>
        <translation>再生位置に拍を挿入(&amp;I)</translation>
    </message>
    <message>
        <source>&amp;Delete Beat at Play Head</source>
        <translation>再生位置の拍を削除(&amp;D)</translation>
    </message>
    <message>
        <source>Tempo from Selected &amp;Bar…</source>
        <translation>選択した小節からのテンポ(&amp;B)…</translation>
    </message>
    <message>
        <source>&amp;Halve Tempo</source>
        <translation>テンポを半分に(&amp;H)</translation>
    </message>
    <message>
        <source>D&amp;ouble Tempo</source>
        <translation>テンポを倍に(&amp;O)</translation>
    </message>
    <message>
        <source>Fix tempo of {take} ({bpm} BPM)</source>
        <translation>{take} のテンポを修正（{bpm} BPM）</translation>
    </message>
    <message>
        <source>Fix tempo…</source>
        <translation>テンポを修正…</translation>
    </message>
    <message>
        <source>Show the take&apos;s own beats under a grid you can drag, and cut the take again on it</source>
        <translation>テイク自身の拍を、ドラッグできるグリッドの下に表示し、そのグリッドでテイクを切り直します</translation>
    </message>
    <message>
        <source>Take</source>
        <translation>テイク</translation>
    </message>
    <message>
        <source>BPM</source>
        <translation>BPM</translation>
    </message>
    <message>
        <source>Confidence</source>
        <translation>信頼度</translation>
    </message>
    <message>
        <source>Segments</source>
        <translation>セグメント</translation>
    </message>
    <message>
        <source>Fix tempo of {take}</source>
        <translation>{take} のテンポを修正</translation>
    </message>
    <message>
        <source>Computing the take&apos;s beat curve…</source>
        <translation>テイクの拍の曲線を計算しています…</translation>
    </message>
    <message>
        <source>Reading the beats of {take}</source>
        <translation>{take} の拍を読み取っています</translation>
    </message>
    <message>
        <source>Cancelled: the beat curve is not drawn; the grid still works.</source>
        <translation>キャンセルしました。拍の曲線は表示されませんが、グリッドは使えます。</translation>
    </message>
    <message>
        <source>time (s)</source>
        <translation>時間（秒）</translation>
    </message>
    <message>
        <source>Tempo (BPM)</source>
        <translation>テンポ（BPM）</translation>
    </message>
    <message>
        <source>First beat</source>
        <translation>最初の拍</translation>
    </message>
    <message>
        <source>The curve is the take&apos;s own movement: its beats are the dips. Drag the first orange line to move the grid, any other to stretch it; thicker lines start a segment. Grey: the beats it is cut on now.</source>
        <translation>曲線はテイク自身の動きの速さで、谷が拍です。最初のオレンジの線をドラッグするとグリッド全体が動き、ほかの線をドラッグするとグリッドが伸び縮みします。太い線からセグメントが始まります。灰色は現在の切り方の拍です。</translation>
    </message>
    <message>
        <source>Library</source>
        <translation>ライブラリ</translation>
    </message>
    <message>
        <source>{take}, as imported: press Generate to dance your moves to the song</source>
        <translation>{take}（読み込んだまま）：「生成」を押すと、あなたの動きで曲に合わせて踊ります</translation>
    </message>
    <message>
        <source>This take is cut on the bars of its song, {song}.</source>
        <translation>このテイクは、一緒に読み込んだ曲 {song} の小節で切られています。</translation>
    </message>
    <message>
        <source>This take is cut on the bars of its song, {song}, which it starts {offset:.3f} s into.</source>
        <translation>このテイクは、一緒に読み込んだ曲 {song} の小節で切られています（曲の {offset:.3f} 秒から始まります）。</translation>
    </message>
    <message>
        <source>OK cuts it on the grid below instead, and it is no longer tied to the song; to keep the song and change where the take sits in it, import it again with its song and an offset.</source>
        <translation>OK を押すと下のグリッドで切り直し、曲との結び付きはなくなります。曲のまま位置だけ変えるには、曲とオフセットを指定してもう一度読み込んでください。</translation>
    </message>
    <message>
        <source>Line</source>
        <translation>横一列</translation>
    </message>
    <message>
        <source>V</source>
        <translation>V字</translation>
    </message>
    <message>
        <source>Diagonal</source>
        <translation>斜め一列</translation>
    </message>
    <message>
        <source>Circle</source>
        <translation>円</translation>
    </message>
    <message>
        <source>Two rows</source>
        <translation>二列</translation>
    </message>
    <message>
        <source>Formation</source>
        <translation>フォーメーション</translation>
    </message>
    <message>
        <source>front (audience)</source>
        <translation>正面（客席）</translation>
    </message>
    <message>
        <source>Add dancer {name}</source>
        <translation>ダンサー {name} を追加</translation>
    </message>
    <message>
        <source>Remove dancer {name}</source>
        <translation>ダンサー {name} を削除</translation>
    </message>
    <message>
        <source>Rename dancer {old} to {new}</source>
        <translation>ダンサー {old} の名前を {new} に変更</translation>
    </message>
    <message>
        <source>Move dancer {name} to place {place}</source>
        <translation>ダンサー {name} を {place} 番目に移動</translation>
    </message>
    <message>
        <source>A project has at most {count} dancers.</source>
        <translation>プロジェクトのダンサーは {count} 人までです。</translation>
    </message>
    <message>
        <source>“{name}” cannot be a dancer&apos;s name: it must be 1 to {count} characters and not another dancer&apos;s.</source>
        <translation>「{name}」はダンサーの名前にできません。1〜{count} 文字で、ほかのダンサーと違う名前にしてください。</translation>
    </message>
    <message>
        <source>Rename Dancer</source>
        <translation>ダンサーの名前を変更</translation>
    </message>
    <message>
        <source>Name of {name}:</source>
        <translation>{name} の名前:</translation>
    </message>
    <message>
        <source>&amp;Add Dancer</source>
        <translation>ダンサーを追加(&amp;A)</translation>
    </message>
    <message>
        <source>&amp;Remove Dancer</source>
        <translation>ダンサーを削除(&amp;R)</translation>
    </message>
    <message>
        <source>Re&amp;name Dancer…</source>
        <translation>ダンサーの名前を変更(&amp;N)…</translation>
    </message>
    <message>
        <source>Move Dancer &amp;Up</source>
        <translation>ダンサーを上へ(&amp;U)</translation>
    </message>
    <message>
        <source>Move Dancer &amp;Down</source>
        <translation>ダンサーを下へ(&amp;D)</translation>
    </message>
    <message>
        <source>&amp;Dancers</source>
        <translation>ダンサー(&amp;D)</translation>
    </message>
    <message>
        <source>Whole</source>
        <translation>全身</translation>
    </message>
    <message>
        <source>Upper</source>
        <translation>上半身</translation>
    </message>
    <message>
        <source>Legs</source>
        <translation>下半身</translation>
    </message>
    <message>
        <source>Which part of this move your Good or ✕ mark is about: the whole body, the arms and upper body, or the legs and hips. Click to change.</source>
        <translation>「良い」や ✕ の印が、このモーションのどの部分についてかを選びます：全身、腕と上半身、脚と腰。クリックで切り替えます。</translation>
    </message>
    <message>
        <source>the arms and upper body</source>
        <translation>腕と上半身</translation>
    </message>
    <message>
        <source>the legs and hips</source>
        <translation>脚と腰</translation>
    </message>
    <message>
        <source>the whole body</source>
        <translation>全身</translation>
    </message>
    <message>
        <source>Judge segment {segment} in bar {bar} on {part}</source>
        <translation>{bar} 小節目のモーション {segment} を{part}で判断する</translation>
    </message>
    <message>
        <source>No move left that the filter lets through: change or clear the filter.</source>
        <translation>フィルターに合うモーションが残っていません。フィルターを変えるか解除してください。</translation>
    </message>
    <message>
        <source>The tempo range is empty: {low} BPM is above {high} BPM.</source>
        <translation>テンポの範囲が空です。{low} BPM が {high} BPM より上です。</translation>
    </message>
    <message>
        <source>Clear the filter of bar {bar}</source>
        <translation>小節 {bar} のフィルターを解除</translation>
    </message>
    <message>
        <source>Filter the search of bar {bar}</source>
        <translation>小節 {bar} の検索にフィルターをかける</translation>
    </message>
    <message>
        <source>takes: {names}</source>
        <translation>テイク: {names}</translation>
    </message>
    <message>
        <source>no take</source>
        <translation>テイクなし</translation>
    </message>
    <message>
        <source>{count} takes</source>
        <translation>{count} テイク</translation>
    </message>
    <message>
        <source>{low}–{high} BPM</source>
        <translation>{low}～{high} BPM</translation>
    </message>
    <message>
        <source>from {low} BPM</source>
        <translation>{low} BPM 以上</translation>
    </message>
    <message>
        <source>up to {high} BPM</source>
        <translation>{high} BPM 以下</translation>
    </message>
    <message>
        <source>mirrored only</source>
        <translation>左右反転のみ</translation>
    </message>
    <message>
        <source>unmirrored only</source>
        <translation>反転なしのみ</translation>
    </message>
    <message>
        <source>{count} moves chosen</source>
        <translation>選んだ {count} モーション</translation>
    </message>
    <message>
        <source>Clear filter</source>
        <translation>フィルターを解除</translation>
    </message>
    <message>
        <source>Search this bar over the whole library again (undoable)</source>
        <translation>この小節をもう一度ライブラリ全体から検索します（元に戻せます）</translation>
    </message>
    <message>
        <source>Filter: {conditions}</source>
        <translation>フィルター: {conditions}</translation>
    </message>
    <message>
        <source>({count} moves)</source>
        <translation>（{count} モーション）</translation>
    </message>
    <message>
        <source>no move matches the filter</source>
        <translation>フィルターに合うモーションがありません</translation>
    </message>
    <message>
        <source>every move the filter lets through has been shown</source>
        <translation>フィルターに合うモーションはすべて表示しました</translation>
    </message>
    <message>
        <source>every candidate has been shown</source>
        <translation>候補はすべて表示しました</translation>
    </message>
    <message>
        <source>Filter the bar&apos;s search</source>
        <translation>小節の検索のフィルター</translation>
    </message>
    <message>
        <source>With their whole routines</source>
        <translation>一緒に踊ったテイクも含める</translation>
    </message>
    <message>
        <source>Also the takes danced together with the selected ones</source>
        <translation>選んだテイクと一緒に踊られたテイクも対象にします</translation>
    </message>
    <message>
        <source>Tempo from</source>
        <translation>テンポ</translation>
    </message>
    <message>
        <source>to</source>
        <translation>～</translation>
    </message>
    <message>
        <source>Mirrored and original moves</source>
        <translation>左右反転と元のモーション</translation>
    </message>
    <message>
        <source>Original moves only</source>
        <translation>元のモーションだけ</translation>
    </message>
    <message>
        <source>Mirrored moves only</source>
        <translation>左右反転したモーションだけ</translation>
    </message>
    <message>
        <source>Search only these</source>
        <translation>これだけで検索</translation>
    </message>
    <message>
        <source>Search the selected bar among the selected takes only (every take when none is selected), with the tempo range and mirror choice above</source>
        <translation>選んだ小節を、選んだテイクの中だけで検索します（テイクを選んでいなければ全テイク）。上のテンポの範囲と左右反転の選択も使います</translation>
    </message>
    <message>
        <source>Search the selected bar over the whole library again</source>
        <translation>選んだ小節をもう一度ライブラリ全体から検索します</translation>
    </message>
    <message>
        <source>Routine</source>
        <translation>ルーティン</translation>
    </message>
    <message>
        <source>Loudness</source>
        <translation>音の大きさ</translation>
    </message>
    <message>
        <source>quiet</source>
        <translation>静か</translation>
    </message>
    <message>
        <source>loud</source>
        <translation>激しい</translation>
    </message>
    <message>
        <source>Laying out the move map</source>
        <translation>動きの地図を作成中</translation>
    </message>
    <message>
        <source>Colour by</source>
        <translation>色分け</translation>
    </message>
    <message>
        <source>Lasso</source>
        <translation>投げ縄</translation>
    </message>
    <message>
        <source>Drag round moves to get a page of them (or Shift+drag)</source>
        <translation>動きを囲むようにドラッグすると、その中から候補が出ます（Shift+ドラッグでも可）</translation>
    </message>
    <message>
        <source>Import moves to see the map.</source>
        <translation>動きを読み込むと地図が表示されます。</translation>
    </message>
    <message>
        <source>Laying out the map of {count} moves…</source>
        <translation>{count} 個の動きの地図を作成中…</translation>
    </message>
    <message>
        <source>{count} moves</source>
        <translation>{count} 個の動き</translation>
    </message>
    <message>
        <source>select a bar, then click the map for moves from there</source>
        <translation>小節を選んでから地図をクリックすると、その辺りの動きが候補になります</translation>
    </message>
    <message>
        <source>click or lasso for a page of bar {bar}</source>
        <translation>クリックか投げ縄で小節 {bar} の候補を表示</translation>
    </message>
    <message>
        <source>Move Map</source>
        <translation>動きの地図</translation>
    </message>
    <message>
        <source>Moves from the map in bar {bar}</source>
        <translation>小節 {bar} に地図から候補</translation>
    </message>
    <message>
        <source>{count} dancers generated; {dancer}: {message}</source>
        <translation>{count} 人のダンサーを生成しました。{dancer}: {message}</translation>
    </message>
    <message>
        <source>{count} staggered</source>
        <translation>開始をずらして {count} 件</translation>
    </message>
    <message>
        <source>{count} curved</source>
        <translation>経路を曲げて {count} 件</translation>
    </message>
    <message>
        <source>{count} widened</source>
        <translation>間隔を広げて {count} 件</translation>
    </message>
    <message>
        <source>{count} tethered</source>
        <translation>立ち位置に寄せて {count} 件</translation>
    </message>
    <message>
        <source>the two dancers are given one spot</source>
        <translation>2 人のダンサーが同じ立ち位置になっています</translation>
    </message>
    <message>
        <source>they overlap even at the widest spacing the stage allows</source>
        <translation>ステージで取れるいちばん広い間隔でも重なります</translation>
    </message>
    <message>
        <source>no staggered start, curved path or wider spacing keeps them apart</source>
        <translation>開始をずらしても、経路を曲げても、間隔を広げても離せません</translation>
    </message>
    <message>
        <source>Bar {bar}: {a} and {b} overlap in {frames} frames: {reason}</source>
        <translation>小節 {bar}: {a} と {b} が {frames} フレーム重なっています: {reason}</translation>
    </message>
    <message>
        <source>Dancers kept apart: {actions}</source>
        <translation>ダンサー同士がぶつからないようにしました: {actions}</translation>
    </message>
    <message>
        <source>, </source>
        <translation>、</translation>
    </message>
    <message>
        <source>; </source>
        <translation>。</translation>
    </message>
    <message>
        <source>Placing the dancers on the stage</source>
        <translation>ダンサーをステージに配置しています</translation>
    </message>
    <message>
        <source>The dancers are not on the stage yet: give every dancer a dance (Generate) and wait for them to be placed.</source>
        <translation>ダンサーがまだステージに配置されていません。全員のダンスを生成して、配置が終わるまでお待ちください。</translation>
    </message>
    <message>
        <source>Every dancer</source>
        <translation>ダンサー全員</translation>
    </message>
    <message>
        <source>Dancers</source>
        <translation>ダンサー</translation>
    </message>
    <message>
        <source>Every dancer on the stage, in one scene.</source>
        <translation>ステージ上のダンサー全員を 1 つのシーンに書き出します。</translation>
    </message>
    <message>
        <source>One file per dancer, named by dancer, in the folder {folder}.</source>
        <translation>ダンサーごとに 1 ファイル（ダンサー名）をフォルダー {folder} に書き出します。</translation>
    </message>
    <message>
        <source>Dancer &amp;Names in the Viewport</source>
        <translation>ビューポートにダンサー名を表示(&amp;N)</translation>
    </message>
    <message numerus="yes">
        <source>%n overlaps left, red on the timeline</source>
        <translation>
            <numerusform>%n 件の重なりが残っています（タイムラインに赤で表示）</numerusform>
        </translation>
    </message>
    <message>
        <source>Each their own</source>
        <translation>各自</translation>
    </message>
    <message>
        <source>Unison</source>
        <translation>ユニゾン</translation>
    </message>
    <message>
        <source>Mirror</source>
        <translation>ミラー</translation>
    </message>
    <message>
        <source>Canon ×{counts}</source>
        <translation>カノン ×{counts}</translation>
    </message>
    <message>
        <source>Move {name} on the stage at bar {bar}</source>
        <translation>小節 {bar} で {name} の立ち位置を移動</translation>
    </message>
    <message>
        <source>Formation {name} at bar {bar}</source>
        <translation>小節 {bar} のフォーメーションを{name}に</translation>
    </message>
    <message>
        <source>Remove the formation at bar {bar}</source>
        <translation>小節 {bar} のフォーメーションを削除</translation>
    </message>
    <message>
        <source>Travel over the bar before bar {bar}</source>
        <translation>小節 {bar} の前の小節で移動</translation>
    </message>
    <message>
        <source>Hold the dancers on their spots</source>
        <translation>ダンサーを立ち位置に固定</translation>
    </message>
    <message>
        <source>Let the dancers travel with their moves</source>
        <translation>ダンサーを動きに合わせて移動させる</translation>
    </message>
    <message>
        <source>Add a dancer first: a mode is for two dancers or more.</source>
        <translation>先にダンサーを追加してください。モードは2人以上のダンサーに使います。</translation>
    </message>
    <message>
        <source>{mode} on bars {bars}</source>
        <translation>小節 {bars} を{mode}に</translation>
    </message>
    <message>
        <source>Allow contact between {a} and {b}</source>
        <translation>{a} と {b} の接触を許可</translation>
    </message>
    <message>
        <source>No contact between {a} and {b}</source>
        <translation>{a} と {b} の接触を許可しない</translation>
    </message>
    <message>
        <source>Over the Bar Before It</source>
        <translation>直前の小節で</translation>
    </message>
    <message>
        <source>&amp;Group</source>
        <translation>グループ(&amp;G)</translation>
    </message>
    <message>
        <source>&amp;Formation</source>
        <translation>フォーメーション(&amp;F)</translation>
    </message>
    <message>
        <source>&amp;Remove Formation Keyframe</source>
        <translation>フォーメーションのキーフレームを削除(&amp;R)</translation>
    </message>
    <message>
        <source>&amp;Travel Into the Keyframe</source>
        <translation>キーフレームへの移動(&amp;T)</translation>
    </message>
    <message>
        <source>&amp;Hold Dancers on Their Spots</source>
        <translation>ダンサーを立ち位置に固定(&amp;H)</translation>
    </message>
    <message>
        <source>&amp;Mode on the Selected Bars</source>
        <translation>選択した小節のモード(&amp;M)</translation>
    </message>
    <message>
        <source>Allow &amp;Contact</source>
        <translation>接触を許可(&amp;C)</translation>
    </message>
    <message>
        <source>{a} and {b}</source>
        <translation>{a} と {b}</translation>
    </message>
    <message>
        <source>(add a dancer first)</source>
        <translation>(先にダンサーを追加してください)</translation>
    </message>
    <message>
        <source>Bar {bar}: formation keyframe</source>
        <translation>小節 {bar}: フォーメーションのキーフレーム</translation>
    </message>
    <message>
        <source>Stage</source>
        <translation>ステージ</translation>
    </message>
    <message numerus="yes">
        <source>Canon by %n counts</source>
        <translation>
            <numerusform>%n カウントずらしのカノン</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Travel over %n counts into bar {bar}</source>
        <translation>
            <numerusform>小節 {bar} まで %n カウントで移動</numerusform>
        </translation>
    </message>
    <message numerus="yes">
        <source>Over %n counts</source>
        <translation>
            <numerusform>%n カウントで</numerusform>
        </translation>
    </message>
    <message>
        <source>Set &amp;Group Move from Routine</source>
        <translation>ルーティンからグループムーブを設定(&amp;G)</translation>
    </message>
    <message>
        <source>Set a group move of {count} dancers on bars {first}–{last}</source>
        <translation>小節 {first}〜{last} に {count} 人のグループムーブを設定</translation>
    </message>
    <message>
        <source>Select the bars of a dancer whose first bar has a move of a take danced together with others.</source>
        <translation>ほかのダンサーと一緒に踊ったテイクのモーションが最初の小節にあるダンサーの小節を選んでください。</translation>
    </message>
    <message>
        <source>No group move from this bar's move: {reason}</source>
        <translation>この小節のモーションからはグループムーブを作れません: {reason}</translation>
    </message>
    <message>
        <source>The routine has {count} dancers: from {name} on the project has only {have}. Add dancers first.</source>
        <translation>このルーティンは {count} 人で踊ります。{name} から後ろには {have} 人しかいません。先にダンサーを追加してください。</translation>
    </message>
    <message>
        <source>Lay out again</source>
        <translation>地図を作り直す</translation>
    </message>
    <message>
        <source>The map&apos;s layout was cancelled.</source>
        <translation>地図の作成を取り消しました。</translation>
    </message>
    <message>
        <source>The map could not be laid out: {error}</source>
        <translation>地図を作成できませんでした: {error}</translation>
    </message>
    <message>
        <source>Mirror {name} on bars {bars}</source>
        <translation>小節 {bars} で {name} をミラー</translation>
    </message>
    <message>
        <source>Do not mirror {name} on bars {bars}</source>
        <translation>小節 {bars} で {name} をミラーしない</translation>
    </message>
    <message>
        <source>Mirror &amp;These Dancers</source>
        <translation>ミラーするダンサー(&amp;T)</translation>
    </message>
    <message>
        <source>Group move</source>
        <translation>グループムーブ</translation>
    </message>
    <message>
        <source>Bar {bar}: group move</source>
        <translation>小節 {bar}: グループムーブ</translation>
    </message>
    <message>
        <source>Bar {bar}: formation keyframe, group move</source>
        <translation>小節 {bar}: フォーメーションのキーフレーム、グループムーブ</translation>
    </message>
    <message>
        <source>The group move on bars {first}–{last} went with {name}: a group move needs two dancers. Their bars keep their moves.</source>
        <translation>小節 {first}〜{last} のグループムーブは {name} とともになくなりました: グループムーブには 2 人以上のダンサーが必要です。各小節のムーブはそのまま残ります。</translation>
    </message>
    <message>
        <source>{name} is in a group move on bar {bar}: its dancers stand where their capture puts them. Drag them on its first bar ({first}) to move the whole group.</source>
        <translation>{name} は小節 {bar} でグループムーブの中にいます: そのダンサーはキャプチャの位置に立ちます。グループ全体を動かすには、最初の小節 ({first}) でドラッグしてください。</translation>
    </message>
    <message>
        <source>Exporting once the dancers are placed on the stage…</source>
        <translation>ダンサーをステージに配置し終えたら書き出します…</translation>
    </message>
    <message>
        <source>group move</source>
        <translation>グループムーブ</translation>
    </message>
    <message>
        <source>{name}'s, mirrored</source>
        <translation>{name} のムーブの鏡像</translation>
    </message>
    <message numerus="yes">
        <source>{name}'s, %n counts late</source>
        <translation>
            <numerusform>{name} のムーブを %n カウント遅れで</numerusform>
        </translation>
    </message>
    <message>
        <source>unison with {name}</source>
        <translation>{name} とユニゾン</translation>
    </message>
    <message numerus="yes">
        <source>%n past the stage's edge (nothing on it kept them apart)</source>
        <translation>
            <numerusform>%n 件はステージの端の外へ（ステージ上では離せませんでした）</numerusform>
        </translation>
    </message>
    <message>
        <source>{name}: {metres} m past the stage's edge (nothing on it kept the dancers apart)</source>
        <translation>{name}：ステージの端から {metres} m 外（ステージ上ではダンサー同士を離せませんでした）</translation>
    </message>
    <message>
        <source>{names} past the stage's edge</source>
        <translation>{names} がステージの端の外</translation>
    </message>
</context>
</TS>
